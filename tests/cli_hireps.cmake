# ctest cli_hireps: `moeps train --method hireps`, its resume after SIGTERM (the same model, steps.log, checkpoint
# and metrics.csv apart from wall-clock columns as an uninterrupted run, with another --threads), `moeps eval` of
# its model and checkpoint, `moeps report`, and the errors of these commands. On the planar reacher, small sizes.
# -DMOEPS=<moeps> -DTIMEOUT=<coreutils timeout or empty> -DWORK=<scratch directory>
include(${CMAKE_CURRENT_LIST_DIR}/script_util.cmake)
file(REMOVE_RECURSE ${WORK})
set(args train --method hireps --task planar-reacher --set options=12 --set samples=200 --set features=15
         --set iterations=400 --seed 3 --eval-every 20 --quiet --no-pictures --eval-grid 6 --eval-draws 4)
execute_process(COMMAND ${MOEPS} ${args} --out ${WORK}/full RESULT_VARIABLE rc OUTPUT_VARIABLE out ERROR_VARIABLE err)
if(NOT rc EQUAL 0 OR NOT out MATCHES "HiREPS on planar-reacher: 12 options, 200 samples per iteration")
  message(FATAL_ERROR "moeps train --method hireps failed (rc=${rc}): ${out}${err}")
endif()
foreach(f model.txt metrics.csv steps.log config.txt checkpoint.txt eval.json summary.json)
  if(NOT EXISTS ${WORK}/full/${f})
    message(FATAL_ERROR "moeps train --method hireps wrote no ${f}")
  endif()
endforeach()
file(READ ${WORK}/full/summary.json summary)
if(NOT summary MATCHES "\"method\":\"hireps\"" OR NOT summary MATCHES "\"env_samples\":80000"
   OR NOT summary MATCHES "\"rejected_steps\":0")
  message(FATAL_ERROR "summary.json: expected method hireps, 400 x 200 = 80000 samples, no rejected step: ${summary}")
endif()

if(TIMEOUT)
  moeps_interrupt_run(cut_at ${TIMEOUT} ${WORK}/cut 400 HiREPS "0.3;0.15;0.6;1.2;0.08;2;4"
                      ${MOEPS} ${args} --checkpoint-every 9)
  file(REMOVE_RECURSE ${WORK}/cut7)
  file(COPY ${WORK}/cut/ DESTINATION ${WORK}/cut7)
  execute_process(COMMAND ${MOEPS} train --out ${WORK}/cut --resume --method diskill RESULT_VARIABLE rc OUTPUT_QUIET
                  ERROR_VARIABLE err)
  if(NOT rc EQUAL 2 OR NOT err MATCHES "--method = 'diskill'.*trains with hireps")
    message(FATAL_ERROR "resume with another --method: expected exit 2 naming it, got rc=${rc}: ${err}")
  endif()
  execute_process(COMMAND ${MOEPS} train --out ${WORK}/cut --resume --task planar-reacher-reference
                  RESULT_VARIABLE rc OUTPUT_QUIET ERROR_VARIABLE err)
  if(NOT rc EQUAL 2 OR NOT err MATCHES "--task = 'planar-reacher-reference'.*trains 'planar-reacher'")
    message(FATAL_ERROR "resume with another --task: expected exit 2 naming it, got rc=${rc}: ${err}")
  endif()
  execute_process(COMMAND ${MOEPS} train --out ${WORK}/cut --resume --threads 2 --quiet --no-pictures --eval-grid 6
                  --eval-draws 4 RESULT_VARIABLE rc OUTPUT_QUIET ERROR_VARIABLE err)
  if(NOT rc EQUAL 0 OR NOT err MATCHES "resuming .* \\(HiREPS on planar-reacher\\) at iteration")
    message(FATAL_ERROR "moeps train --resume of a HiREPS run failed (rc=${rc}): ${err}")
  endif()
  moeps_require_same_file(${WORK}/full/model.txt ${WORK}/cut/model.txt "resumed HiREPS model.txt")
  moeps_require_same_file(${WORK}/full/steps.log ${WORK}/cut/steps.log "resumed HiREPS steps.log")
  moeps_require_same_file(${WORK}/full/checkpoint.txt ${WORK}/cut/checkpoint.txt "resumed HiREPS checkpoint")
  moeps_require_same_file(${WORK}/full/eval.json ${WORK}/cut/eval.json "resumed HiREPS eval.json")
  moeps_require_same_csv_but_seconds(${WORK}/full/metrics.csv ${WORK}/cut/metrics.csv "resumed HiREPS metrics.csv")
  # --eval-every on a resume takes effect (it used to be ignored), is kept in the checkpoint, and leaves the
  # training as it was.
  execute_process(COMMAND ${MOEPS} train --out ${WORK}/cut7 --resume --eval-every 7 --quiet --no-pictures
                  --eval-grid 6 --eval-draws 4 RESULT_VARIABLE rc OUTPUT_QUIET ERROR_VARIABLE err)
  if(NOT rc EQUAL 0)
    message(FATAL_ERROR "moeps train --resume --eval-every 7 of a HiREPS run failed (rc=${rc}): ${err}")
  endif()
  moeps_require_same_file(${WORK}/full/model.txt ${WORK}/cut7/model.txt "HiREPS model.txt resumed with --eval-every 7")
  moeps_require_test_rows(${WORK}/cut7/metrics.csv 7 ${cut_at} 400 "HiREPS resumed with --eval-every 7")
  file(READ ${WORK}/cut7/checkpoint.txt ck)
  if(NOT ck MATCHES "eval_every = 7")
    message(FATAL_ERROR "HiREPS resumed with --eval-every 7: its checkpoint does not keep it")
  endif()
endif()

# eval --exclude-last is refused for a HiREPS run (its options all train from the start).
moeps_require_exclude_last_refused(${MOEPS} ${WORK}/full HiREPS)
# eval: SVSL's protocol on the model and on the checkpoint.
foreach(m model.txt checkpoint.txt)
  execute_process(COMMAND ${MOEPS} eval --model ${WORK}/full/${m} --task planar-reacher --grid 6 --draws 4
                  RESULT_VARIABLE rc OUTPUT_VARIABLE out ERROR_VARIABLE err)
  if(NOT rc EQUAL 0 OR NOT out MATCHES "success_rate")
    message(FATAL_ERROR "moeps eval of a HiREPS ${m} failed (rc=${rc}): ${out}${err}")
  endif()
endforeach()
execute_process(COMMAND ${MOEPS} eval --model ${WORK}/full/checkpoint.txt --task planar-reacher-reference --grid 6
                RESULT_VARIABLE rc OUTPUT_QUIET ERROR_VARIABLE err)
if(NOT rc EQUAL 3 OR NOT err MATCHES "HiREPS run on 'planar-reacher'")
  message(FATAL_ERROR "eval of a HiREPS checkpoint for another task: expected exit 3 naming it, got rc=${rc}: ${err}")
endif()

# report: the run is recognised as HiREPS.
execute_process(COMMAND ${MOEPS} report ${WORK}/full --out ${WORK}/report --column test_reward
                RESULT_VARIABLE rc OUTPUT_VARIABLE out ERROR_VARIABLE err)
if(NOT rc EQUAL 0 OR NOT out MATCHES "hireps +1")
  message(FATAL_ERROR "moeps report of a HiREPS run failed (rc=${rc}): ${out}${err}")
endif()

# Bad input: an unknown key and a bad value are usage errors naming them; a file for another task is refused.
execute_process(COMMAND ${MOEPS} train --method hireps --task planar-reacher --set kapa=0.5 --out ${WORK}/bad
                RESULT_VARIABLE rc OUTPUT_QUIET ERROR_VARIABLE err)
if(NOT rc EQUAL 2 OR NOT err MATCHES "unknown HiREPS config key 'kapa'; did you mean 'kappa'\\?")
  message(FATAL_ERROR "--set kapa=0.5: expected exit 2 naming the key and the nearest known one, got "
                      "rc=${rc}: ${err}")
endif()
execute_process(COMMAND ${MOEPS} train --method hireps --task planar-reacher --set kappa=1.5 --out ${WORK}/bad
                RESULT_VARIABLE rc OUTPUT_QUIET ERROR_VARIABLE err)
if(NOT rc EQUAL 2 OR NOT err MATCHES "config: kappa = 1.5: must be in")
  message(FATAL_ERROR "--set kappa=1.5: expected exit 2 naming the field and value, got rc=${rc}: ${err}")
endif()
execute_process(COMMAND ${MOEPS} train --method hireps --config ${WORK}/full/config.txt
                --task planar-reacher-reference --out ${WORK}/bad RESULT_VARIABLE rc OUTPUT_QUIET ERROR_VARIABLE err)
if(NOT rc EQUAL 2 OR NOT err MATCHES "sets task = 'planar-reacher'")
  message(FATAL_ERROR "--config of a planar-reacher run with another --task: expected exit 2, got rc=${rc}: ${err}")
endif()
if(EXISTS ${WORK}/bad/checkpoint.txt)
  message(FATAL_ERROR "a refused train wrote ${WORK}/bad/checkpoint.txt")
endif()
# `moeps replay` shows an unfinished run as `moeps eval` does: a beer-pong run's checkpoint.txt replays like its
# model.txt (the same component, the same reward), and the checkpoint's iteration is named.
execute_process(COMMAND ${MOEPS} backends OUTPUT_VARIABLE backends)
if(backends MATCHES "mujoco +available")
  execute_process(COMMAND ${MOEPS} train --method hireps --task beerpong --set options=3 --set samples=40
                  --set iterations=2 --seed 1 --eval-every 0 --quiet --no-pictures --eval-grid 2 --eval-draws 1
                  --out ${WORK}/bp RESULT_VARIABLE rc OUTPUT_QUIET ERROR_VARIABLE err)
  if(NOT rc EQUAL 0 OR NOT EXISTS ${WORK}/bp/checkpoint.txt)
    message(FATAL_ERROR "a 2-iteration HiREPS beer-pong run failed (rc=${rc}): ${err}")
  endif()
  set(rewards "")
  foreach(f checkpoint.txt model.txt)
    execute_process(COMMAND ${MOEPS} replay --model ${WORK}/bp/${f} --task beerpong --context 0,-1.8 --component 1
                    --out ${WORK}/replay_${f} RESULT_VARIABLE rc OUTPUT_VARIABLE out ERROR_VARIABLE err)
    if(NOT rc EQUAL 0 OR NOT out MATCHES "component 1 at context \\(0, -1.8\\): [^\n]*reward ([-0-9.e+]+)"
       OR NOT EXISTS ${WORK}/replay_${f}/trajectory.csv)
      message(FATAL_ERROR "moeps replay --model ${f} of a HiREPS beer-pong run (rc=${rc}): ${out}${err}")
    endif()
    list(APPEND rewards "${CMAKE_MATCH_1}")
    if(f STREQUAL "checkpoint.txt" AND NOT out MATCHES "model of the checkpoint at iteration 2 of 2")
      message(FATAL_ERROR "moeps replay of a checkpoint does not name its iteration: ${out}")
    endif()
  endforeach()
  list(GET rewards 0 r_ckpt)
  list(GET rewards 1 r_model)
  if(NOT r_ckpt STREQUAL r_model)
    message(FATAL_ERROR "replay of the checkpoint (reward ${r_ckpt}) and of the model (${r_model}) differ")
  endif()
endif()
