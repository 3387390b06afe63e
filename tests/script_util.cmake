# Helpers shared by the ctest scripts (include()d with -P scripts).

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
cmake_policy(POP)
