# ctest cli_resume: `moeps train` stopped by SIGTERM mid-run and continued with --resume (with another --threads and
# --checkpoint-every) writes the same model.txt as an uninterrupted run, cuts metrics.csv back to the checkpoint,
# and counts the training time of both sessions; a resume with a changed seed, config or task is refused.
# -DMOEPS=<moeps> -DTIMEOUT=<coreutils timeout> -DWORK=<scratch directory>
include(${CMAKE_CURRENT_LIST_DIR}/script_util.cmake)
file(REMOVE_RECURSE ${WORK})
set(args train --set preset=planar-reacher-small --set components=8 --seed 3 --quiet --no-pictures)
execute_process(COMMAND ${MOEPS} ${args} --out ${WORK}/full RESULT_VARIABLE rc OUTPUT_QUIET ERROR_VARIABLE err)
if(NOT rc EQUAL 0)
  message(FATAL_ERROR "uninterrupted train failed (rc=${rc}): ${err}")
endif()
# Stop it part-way (the run takes ~0.5 s here); try other delays until one lands inside the training loop.
set(interrupted FALSE)
foreach(delay 0.3 0.15 0.6 1.5 0.05)
  file(REMOVE_RECURSE ${WORK}/cut)
  execute_process(COMMAND ${TIMEOUT} -s TERM ${delay} ${MOEPS} ${args} --out ${WORK}/cut
                  RESULT_VARIABLE rc OUTPUT_QUIET ERROR_VARIABLE err)
  if(err MATCHES "interrupted at iteration ([0-9]+)" AND EXISTS ${WORK}/cut/checkpoint.txt)
    set(interrupted TRUE)
    set(cut_at ${CMAKE_MATCH_1})
    break()
  endif()
endforeach()
if(NOT interrupted)
  message(FATAL_ERROR "could not interrupt a run inside its training loop (last: rc=${rc}: ${err})")
endif()
# Resuming with changed settings. Refused, naming the option, and leaving the run untouched: --seed, --set,
# --config (the config and the seed come from the checkpoint) and --task (the checkpoint names its task; a
# checkpoint of the same dimensions would otherwise go on under another reward). Allowed: --threads (results do
# not depend on it) and --checkpoint-every (when to write, not what): the resume below uses both and must still
# give the uninterrupted run's files.
file(WRITE ${WORK}/other.cfg "alpha = 0.2\n")
# A refused resume must leave the run's files as they were: remember_run() keeps them, require_run_unchanged()
# compares.
set(run_files checkpoint.txt metrics.csv steps.log config.txt)
macro(remember_run dir)
  foreach(f IN LISTS run_files)
    file(READ ${dir}/${f} before_${f})
  endforeach()
endmacro()
macro(require_run_unchanged dir what)
  foreach(f IN LISTS run_files)
    file(READ ${dir}/${f} now)
    if(NOT now STREQUAL before_${f})
      message(FATAL_ERROR "${what} was refused but changed ${f}")
    endif()
  endforeach()
endmacro()
remember_run(${WORK}/cut)
foreach(change "--seed;4;with --seed = 4" "--set;alpha=0.2;with --set = 'alpha=0.2'"
               "--config;${WORK}/other.cfg;with --config = '${WORK}/other.cfg'" "--set;seed=3;with --set = 'seed=3'"
               "--task;planar-reacher-reference;planar-reacher-reference")
  list(GET change 0 option)
  list(GET change 1 value)
  list(GET change 2 named)
  execute_process(COMMAND ${MOEPS} train --out ${WORK}/cut --resume --quiet --no-pictures ${option} ${value}
                  RESULT_VARIABLE rc OUTPUT_VARIABLE out ERROR_VARIABLE err)
  string(FIND "${out}${err}" "${named}" at)
  if(rc EQUAL 0 OR rc EQUAL 1 OR at LESS 0)
    message(FATAL_ERROR "--resume ${option} ${value}: expected a refusal (exit 2 or 3) naming '${named}', got "
                        "rc=${rc}: ${out} ${err}")
  endif()
  if(option STREQUAL "--task" AND NOT "${out}${err}" MATCHES "task")
    message(FATAL_ERROR "--resume --task ${value}: the refusal does not say it is about the task: ${err}")
  endif()
  require_run_unchanged(${WORK}/cut "--resume ${option} ${value}")
endforeach()
execute_process(COMMAND ${MOEPS} train --out ${WORK}/cut --resume --quiet --no-pictures --threads 2
                        --checkpoint-every 40 RESULT_VARIABLE rc OUTPUT_VARIABLE out ERROR_VARIABLE err)
if(NOT rc EQUAL 0)
  message(FATAL_ERROR "resume (--threads 2 --checkpoint-every 40) failed (rc=${rc}): ${out} ${err}")
endif()
moeps_require_same_file(${WORK}/full/model.txt ${WORK}/cut/model.txt "interrupt at ${cut_at} + resume")
# metrics.csv: one row per iteration, 1..1250, no duplicates from the cut.
file(STRINGS ${WORK}/cut/metrics.csv rows)
list(LENGTH rows n)
if(NOT n EQUAL 1251)
  message(FATAL_ERROR "metrics.csv has ${n} lines after the resume, expected the header + 1250 iterations")
endif()
# ... and equal to the uninterrupted run's apart from the wall-clock seconds columns; steps.log equal.
moeps_require_same_csv_but_seconds(${WORK}/full/metrics.csv ${WORK}/cut/metrics.csv "metrics.csv after the resume")
moeps_require_same_file(${WORK}/full/steps.log ${WORK}/cut/steps.log "steps.log after the resume")
# summary.json: seconds (all sessions) >= seconds_this_session, resumed_from = the cut.
file(READ ${WORK}/cut/summary.json s)
string(JSON total GET "${s}" seconds)
string(JSON session GET "${s}" seconds_this_session)
string(JSON from GET "${s}" resumed_from)
if(NOT from EQUAL cut_at OR total LESS session OR total EQUAL session)
  message(FATAL_ERROR "summary.json: seconds ${total}, seconds_this_session ${session}, resumed_from ${from} "
                      "(cut at ${cut_at}): the earlier session's time is not counted")
endif()
message(STATUS "interrupted at ${cut_at}, resumed: same model.txt; seconds ${total} (this session ${session})")

# The prior phase's keys (none is read before that phase, iteration 1201 of 1250 here) may change on a resume
# that has not reached it: the result is a fresh run's with the changed keys, and steps.log records the change.
# Once the run is complete they are refused, naming the key, and nothing changes.
set(prior_sets --set prior_component_samples=7 --set prior_entropy_gamma=0.5)
execute_process(COMMAND ${MOEPS} ${args} ${prior_sets} --out ${WORK}/amended_fresh RESULT_VARIABLE rc OUTPUT_QUIET
                ERROR_VARIABLE err)
if(NOT rc EQUAL 0)
  message(FATAL_ERROR "train with the changed prior keys failed (rc=${rc}): ${err}")
endif()
file(READ ${WORK}/full/model.txt m_full)
file(READ ${WORK}/amended_fresh/model.txt m_amended)
if(m_full STREQUAL m_amended)
  message(FATAL_ERROR "prior_component_samples=7 did not change the model: the check below could not fail")
endif()
moeps_interrupt_run(amend_at ${TIMEOUT} ${WORK}/amended 1200 "planar-reacher-small" "0.15;0.05;0.3;0.6"
                    ${MOEPS} ${args})
execute_process(COMMAND ${MOEPS} train --out ${WORK}/amended --resume --quiet --no-pictures ${prior_sets}
                RESULT_VARIABLE rc OUTPUT_VARIABLE out ERROR_VARIABLE err)
if(NOT rc EQUAL 0 OR NOT err MATCHES "prior_component_samples = 7 \\(was 40\\)")
  message(FATAL_ERROR "resume at ${amend_at} with the prior keys changed: rc=${rc}: ${out} ${err}")
endif()
moeps_require_same_file(${WORK}/amended_fresh/model.txt ${WORK}/amended/model.txt "prior keys changed on a resume")
file(READ ${WORK}/amended/steps.log log)
if(NOT log MATCHES "\n${amend_at} resume: prior_entropy_gamma = 0.5 \\(was 0.99\\)\n")
  message(FATAL_ERROR "steps.log does not record the changed key at iteration ${amend_at}")
endif()
remember_run(${WORK}/cut)
execute_process(COMMAND ${MOEPS} train --out ${WORK}/cut --resume --quiet --no-pictures --set prior_iterations=60
                RESULT_VARIABLE rc OUTPUT_VARIABLE out ERROR_VARIABLE err)
if(NOT rc EQUAL 2 OR NOT err MATCHES "prior_iterations" OR NOT err MATCHES "complete")
  message(FATAL_ERROR "--resume --set prior_iterations=60 of a complete run: expected exit 2 naming the key, got "
                      "rc=${rc}: ${out} ${err}")
endif()
require_run_unchanged(${WORK}/cut "--resume --set prior_iterations=60")
message(STATUS "prior keys changed on a resume at ${amend_at}: same model.txt as a fresh run with them")

# The test-set evaluation of the whole model (--eval-every, default 50): metrics.csv columns test_reward and
# test_success, filled at every 50th iteration and at the last, empty elsewhere; and training untouched by it:
# --eval-every 1 and 0 give the same model.txt and steps.log as the default.
foreach(n 1 0)
  execute_process(COMMAND ${MOEPS} ${args} --eval-every ${n} --out ${WORK}/eval${n} RESULT_VARIABLE rc OUTPUT_QUIET
                  ERROR_VARIABLE err)
  if(NOT rc EQUAL 0)
    message(FATAL_ERROR "train --eval-every ${n} failed (rc=${rc}): ${err}")
  endif()
  moeps_require_same_file(${WORK}/full/model.txt ${WORK}/eval${n}/model.txt "model.txt with --eval-every ${n}")
  moeps_require_same_file(${WORK}/full/steps.log ${WORK}/eval${n}/steps.log "steps.log with --eval-every ${n}")
endforeach()
# Per run: the expected evaluated iterations (every `every`-th and the last, 1250), the others must be empty.
foreach(run "full;50" "eval1;1" "eval0;0")
  list(GET run 0 name)
  list(GET run 1 every)
  file(STRINGS ${WORK}/${name}/metrics.csv rows)
  list(POP_FRONT rows header)
  string(REPLACE "," ";" names "${header}")
  list(FIND names test_reward ir)
  list(FIND names test_success is)
  list(FIND names iteration ii)
  if(ir LESS 0 OR is LESS 0)
    message(FATAL_ERROR "${name}/metrics.csv: no test_reward / test_success column: ${header}")
  endif()
  set(filled 0)
  foreach(r IN LISTS rows)
    # Empty cells kept: split on ',' by regex, not as a CMake list (which could drop empty elements).
    string(REGEX MATCHALL "[^,]*," cells "${r},")
    list(GET cells ${ii} it)
    list(GET cells ${ir} reward)
    list(GET cells ${is} success)
    string(REPLACE "," "" it "${it}")
    string(REPLACE "," "" reward "${reward}")
    string(REPLACE "," "" success "${success}")
    set(want FALSE)
    if(every GREATER 0)
      math(EXPR rem "${it} % ${every}")
      if(rem EQUAL 0 OR it EQUAL 1250)
        set(want TRUE)
      endif()
    endif()
    if(want)
      if(NOT reward MATCHES "^-?[0-9]+(\\.[0-9]+)?(e[-+][0-9]+)?$" OR NOT success MATCHES "^(0|1|0\\.[0-9]+)$")
        message(FATAL_ERROR "${name}/metrics.csv iteration ${it}: test_reward '${reward}', test_success "
                            "'${success}': expected a finite reward and a rate in [0, 1]")
      endif()
      math(EXPR filled "${filled} + 1")
    elseif(NOT reward STREQUAL "" OR NOT success STREQUAL "")
      message(FATAL_ERROR "${name}/metrics.csv iteration ${it}: test cells '${reward}', '${success}' where no "
                          "evaluation was due (--eval-every ${every})")
    endif()
  endforeach()
  message(STATUS "${name}: ${filled} rows with a test-set evaluation (--eval-every ${every})")
endforeach()
file(READ ${WORK}/full/summary.json s)
string(JSON test_s GET "${s}" seconds_test_eval)
string(JSON test_n GET "${s}" test_evaluations_this_session)
if(NOT test_n EQUAL 25 OR test_s LESS 0)
  message(FATAL_ERROR "summary.json: seconds_test_eval ${test_s}, test_evaluations_this_session ${test_n} "
                      "(expected 25 evaluations in 1250 iterations)")
endif()
