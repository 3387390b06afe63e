# ctest cli_resume: `moeps train` stopped by SIGTERM mid-run and continued with --resume writes the same model.txt
# as an uninterrupted run, cuts metrics.csv back to the checkpoint, and counts the training time of both sessions.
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
execute_process(COMMAND ${MOEPS} train --out ${WORK}/cut --resume --quiet --no-pictures RESULT_VARIABLE rc
                OUTPUT_VARIABLE out ERROR_VARIABLE err)
if(NOT rc EQUAL 0)
  message(FATAL_ERROR "resume failed (rc=${rc}): ${out} ${err}")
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
