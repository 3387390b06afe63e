# Helpers shared by the ctest scripts (include()d with -P scripts).

# moeps_interrupt_run(OUT_CUT TIMEOUT DIR LAST WHAT DELAYS COMMAND...): runs COMMAND --out DIR under
# `TIMEOUT -s TERM delay` for each delay in the list DELAYS until it stops with "interrupted at iteration N" and a
# checkpoint, N before LAST (the run's last iteration: a cut there would leave a resume nothing to train). OUT_CUT
# receives N; fails naming WHAT if no delay interrupts the run inside its training loop.
function(moeps_interrupt_run out_cut timeout dir last what delays)
  foreach(delay IN LISTS delays)
    file(REMOVE_RECURSE ${dir})
    execute_process(COMMAND ${timeout} -s TERM ${delay} ${ARGN} --out ${dir}
                    RESULT_VARIABLE rc OUTPUT_QUIET ERROR_VARIABLE err)
    if(err MATCHES "interrupted at iteration ([0-9]+)" AND EXISTS ${dir}/checkpoint.txt AND CMAKE_MATCH_1 LESS last)
      set(${out_cut} ${CMAKE_MATCH_1} PARENT_SCOPE)
      return()
    endif()
  endforeach()
  message(FATAL_ERROR "could not interrupt a ${what} run inside its training loop (last: rc=${rc}: ${err})")
endfunction()

# Fails with a message naming both files unless they have the same contents.
function(moeps_require_same_file a b what)
  file(READ ${a} ca)
  file(READ ${b} cb)
  if(NOT ca STREQUAL cb)
    message(FATAL_ERROR "${what}: ${b} differs from ${a}")
  endif()
endfunction()

# Fails unless two CSV files (a header, then rows) are equal apart from their wall-clock columns: those whose
# header name contains "seconds".
# list() must keep empty cells (a -P script starts with the old CMP0007, which drops empty elements and would
# shift the columns of a row with empty cells); a function keeps the policies of its definition.
cmake_policy(PUSH)
cmake_policy(SET CMP0007 NEW)
function(moeps_require_same_csv_but_seconds a b what)
  foreach(f a b)
    file(STRINGS ${${f}} rows)
    list(POP_FRONT rows header)
    string(REPLACE "," ";" names "${header}")
    set(drop "")
    set(i 0)
    foreach(n IN LISTS names)
      if(n MATCHES "seconds")
        list(PREPEND drop ${i})  # highest first, so that removing one keeps the others' indices
      endif()
      math(EXPR i "${i} + 1")
    endforeach()
    set(kept "${header}")
    foreach(r IN LISTS rows)
      string(REPLACE "," ";" fields "${r}")
      foreach(j IN LISTS drop)
        list(LENGTH fields nf)
        if(j LESS nf)
          list(REMOVE_AT fields ${j})
        endif()
      endforeach()
      string(REPLACE ";" "," r "${fields}")
      string(APPEND kept "\n${r}")
    endforeach()
    set(text_${f} "${kept}")
  endforeach()
  if(NOT text_a STREQUAL text_b)
    message(FATAL_ERROR "${what}: ${b} differs from ${a} (apart from the seconds columns)")
  endif()
endfunction()

# Fails unless the rows of a metrics.csv after iteration `from` have their test_reward cell filled exactly where
# an evaluation was due: every `every`-th iteration (every > 0) and iteration `last` (0: none).
function(moeps_require_test_rows csv every from last what)
  file(STRINGS ${csv} rows)
  list(POP_FRONT rows header)
  string(REPLACE "," ";" names "${header}")
  list(FIND names iteration ii)
  list(FIND names test_reward ir)
  if(ii LESS 0 OR ir LESS 0)
    message(FATAL_ERROR "${what}: ${csv} has no iteration or test_reward column: ${header}")
  endif()
  set(filled 0)
  foreach(r IN LISTS rows)
    string(REGEX MATCHALL "[^,]*," cells "${r},")
    list(GET cells ${ii} it)
    list(GET cells ${ir} reward)
    string(REPLACE "," "" it "${it}")
    string(REPLACE "," "" reward "${reward}")
    if(it GREATER from)
      math(EXPR rem "${it} % ${every}")
      if(rem EQUAL 0 OR it EQUAL last)
        if(reward STREQUAL "")
          message(FATAL_ERROR "${what}: ${csv} iteration ${it}: no test_reward where --eval-every ${every} is due")
        endif()
        math(EXPR filled "${filled} + 1")
      elseif(NOT reward STREQUAL "")
        message(FATAL_ERROR "${what}: ${csv} iteration ${it}: test_reward '${reward}' where --eval-every ${every} "
                            "is not due")
      endif()
    endif()
  endforeach()
  if(filled EQUAL 0)
    message(FATAL_ERROR "${what}: ${csv} has no evaluated row after iteration ${from}")
  endif()
endfunction()
cmake_policy(POP)

# moeps_require_exclude_last_refused(MOEPS DIR NAME): `moeps eval --exclude-last` (SVSL's protocol: its newest
# component is still in training) exits 2 for the baseline run in DIR (NAME: HiREPS or LaDiPS), whose options all
# train from the start: on its checkpoint.txt and on its model.txt (known by the run's config.txt).
function(moeps_require_exclude_last_refused moeps dir name)
  foreach(m model.txt checkpoint.txt)
    execute_process(COMMAND ${moeps} eval --model ${dir}/${m} --task planar-reacher --grid 6 --draws 4 --exclude-last
                    RESULT_VARIABLE rc OUTPUT_QUIET ERROR_VARIABLE err)
    if(NOT rc EQUAL 2 OR NOT err MATCHES "--exclude-last = \\(given\\): the model is a ${name} run's")
      message(FATAL_ERROR "eval --exclude-last of a ${name} ${m}: expected exit 2, got rc=${rc}: ${err}")
    endif()
  endforeach()
endfunction()
