# ctest cli_ladips: `moeps train --method ladips`, its resume after SIGTERM (the same model, steps.log, checkpoint
# and metrics.csv apart from wall-clock columns as an uninterrupted run, with another --threads), `moeps eval` of
# its model and checkpoint, `moeps report`, and the errors of these commands. On the planar reacher, small sizes.
# -DMOEPS=<moeps> -DTIMEOUT=<coreutils timeout or empty> -DWORK=<scratch directory>
include(${CMAKE_CURRENT_LIST_DIR}/script_util.cmake)
file(REMOVE_RECURSE ${WORK})
set(args train --method ladips --task planar-reacher --set options=12 --set samples=200
         --set gating_entropy_min=1.5 --set reuse=2 --set iterations=150 --seed 3 --eval-every 20 --quiet --no-pictures --eval-grid 6 --eval-draws 4)
execute_process(COMMAND ${MOEPS} ${args} --out ${WORK}/full RESULT_VARIABLE rc OUTPUT_VARIABLE out ERROR_VARIABLE err)
if(NOT rc EQUAL 0 OR NOT out MATCHES "LaDiPS \\(reconstruction\\) on planar-reacher: 12 options, 200 samples per iteration")
  message(FATAL_ERROR "moeps train --method ladips failed (rc=${rc}): ${out}${err}")
endif()
foreach(f model.txt metrics.csv steps.log config.txt checkpoint.txt eval.json summary.json)
  if(NOT EXISTS ${WORK}/full/${f})
    message(FATAL_ERROR "moeps train --method ladips wrote no ${f}")
  endif()
endforeach()
file(READ ${WORK}/full/summary.json summary)
if(NOT summary MATCHES "\"method\":\"ladips\"" OR NOT summary MATCHES "\"env_samples\":30000"
   OR NOT summary MATCHES "\"rejected_steps\":0")
  message(FATAL_ERROR "summary.json: expected method ladips, 150 x 200 = 30000 samples, no rejected gating step: ${summary}")
endif()

if(TIMEOUT)
  set(interrupted FALSE)
  foreach(delay 0.3 0.15 0.6 1.2 0.08 2 4)
    file(REMOVE_RECURSE ${WORK}/cut)
    execute_process(COMMAND ${TIMEOUT} -s TERM ${delay} ${MOEPS} ${args} --checkpoint-every 9 --out ${WORK}/cut
                    RESULT_VARIABLE rc OUTPUT_QUIET ERROR_VARIABLE err)
    if(err MATCHES "interrupted at iteration ([0-9]+)" AND EXISTS ${WORK}/cut/checkpoint.txt)
      set(interrupted TRUE)
      break()
    endif()
  endforeach()
  if(NOT interrupted)
    message(FATAL_ERROR "could not interrupt a LaDiPS run inside its training loop (last: rc=${rc}: ${err})")
  endif()
  execute_process(COMMAND ${MOEPS} train --out ${WORK}/cut --resume --method diskill RESULT_VARIABLE rc OUTPUT_QUIET
                  ERROR_VARIABLE err)
  if(NOT rc EQUAL 2 OR NOT err MATCHES "--method = 'diskill'.*trains with ladips")
    message(FATAL_ERROR "resume with another --method: expected exit 2 naming it, got rc=${rc}: ${err}")
  endif()
  execute_process(COMMAND ${MOEPS} train --out ${WORK}/cut --resume --task planar-reacher-reference
                  RESULT_VARIABLE rc OUTPUT_QUIET ERROR_VARIABLE err)
  if(NOT rc EQUAL 2 OR NOT err MATCHES "--task = 'planar-reacher-reference'.*trains 'planar-reacher'")
    message(FATAL_ERROR "resume with another --task: expected exit 2 naming it, got rc=${rc}: ${err}")
  endif()
  execute_process(COMMAND ${MOEPS} train --out ${WORK}/cut --resume --threads 2 --quiet --no-pictures --eval-grid 6
                  --eval-draws 4 RESULT_VARIABLE rc OUTPUT_QUIET ERROR_VARIABLE err)
  if(NOT rc EQUAL 0 OR NOT err MATCHES "resuming .* \\(LaDiPS \\(reconstruction\\) on planar-reacher\\) at iteration")
    message(FATAL_ERROR "moeps train --resume of a LaDiPS run failed (rc=${rc}): ${err}")
  endif()
  moeps_require_same_file(${WORK}/full/model.txt ${WORK}/cut/model.txt "resumed LaDiPS model.txt")
  moeps_require_same_file(${WORK}/full/steps.log ${WORK}/cut/steps.log "resumed LaDiPS steps.log")
  moeps_require_same_file(${WORK}/full/checkpoint.txt ${WORK}/cut/checkpoint.txt "resumed LaDiPS checkpoint")
  moeps_require_same_file(${WORK}/full/eval.json ${WORK}/cut/eval.json "resumed LaDiPS eval.json")
  moeps_require_same_csv_but_seconds(${WORK}/full/metrics.csv ${WORK}/cut/metrics.csv "resumed LaDiPS metrics.csv")
endif()

# eval --exclude-last is refused for a LaDiPS run (its options all train from the start).
moeps_require_exclude_last_refused(${MOEPS} ${WORK}/full LaDiPS)
# eval: SVSL's protocol on the model and on the checkpoint.
foreach(m model.txt checkpoint.txt)
  execute_process(COMMAND ${MOEPS} eval --model ${WORK}/full/${m} --task planar-reacher --grid 6 --draws 4
                  RESULT_VARIABLE rc OUTPUT_VARIABLE out ERROR_VARIABLE err)
  if(NOT rc EQUAL 0 OR NOT out MATCHES "success_rate")
    message(FATAL_ERROR "moeps eval of a LaDiPS ${m} failed (rc=${rc}): ${out}${err}")
  endif()
endforeach()
execute_process(COMMAND ${MOEPS} eval --model ${WORK}/full/checkpoint.txt --task planar-reacher-reference --grid 6
                RESULT_VARIABLE rc OUTPUT_QUIET ERROR_VARIABLE err)
if(NOT rc EQUAL 3 OR NOT err MATCHES "LaDiPS \\(reconstruction\\) run on 'planar-reacher'")
  message(FATAL_ERROR "eval of a LaDiPS checkpoint for another task: expected exit 3 naming it, got rc=${rc}: ${err}")
endif()

# report: the run is recognised as LaDiPS.
execute_process(COMMAND ${MOEPS} report ${WORK}/full --out ${WORK}/report --column test_reward
                RESULT_VARIABLE rc OUTPUT_VARIABLE out ERROR_VARIABLE err)
if(NOT rc EQUAL 0 OR NOT out MATCHES "ladips +1")
  message(FATAL_ERROR "moeps report of a LaDiPS run failed (rc=${rc}): ${out}${err}")
endif()

# Bad input: an unknown key and a bad value are usage errors naming them; a file for another task is refused.
execute_process(COMMAND ${MOEPS} train --method ladips --task planar-reacher --set kapa=0.5 --out ${WORK}/bad
                RESULT_VARIABLE rc OUTPUT_QUIET ERROR_VARIABLE err)
if(NOT rc EQUAL 2 OR NOT err MATCHES "unknown LaDiPS config key 'kapa' \\(known")
  message(FATAL_ERROR "--set kapa=0.5: expected exit 2 naming the key (no LaDiPS key is near it), got "
                      "rc=${rc}: ${err}")
endif()
execute_process(COMMAND ${MOEPS} train --method ladips --task planar-reacher --set epsilon_gating=-1 --out ${WORK}/bad
                RESULT_VARIABLE rc OUTPUT_QUIET ERROR_VARIABLE err)
if(NOT rc EQUAL 2 OR NOT err MATCHES "config: epsilon_gating = -1: must be")
  message(FATAL_ERROR "--set epsilon_gating=-1: expected exit 2 naming the field and value, got rc=${rc}: ${err}")
endif()
execute_process(COMMAND ${MOEPS} train --method ladips --config ${WORK}/full/config.txt
                --task planar-reacher-reference --out ${WORK}/bad RESULT_VARIABLE rc OUTPUT_QUIET ERROR_VARIABLE err)
if(NOT rc EQUAL 2 OR NOT err MATCHES "sets task = 'planar-reacher'")
  message(FATAL_ERROR "--config of a planar-reacher run with another --task: expected exit 2, got rc=${rc}: ${err}")
endif()
if(EXISTS ${WORK}/bad/checkpoint.txt)
  message(FATAL_ERROR "a refused train wrote ${WORK}/bad/checkpoint.txt")
endif()
