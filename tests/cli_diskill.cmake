# ctest cli_diskill: `moeps train --method diskill|bbrl`, its resume after SIGTERM (the same model, steps.log and
# metrics.csv apart from wall-clock columns as an uninterrupted run, with another --threads), `moeps eval` of its
# model, `moeps report`, and the errors of these commands. On the planar reacher (no MuJoCo needed), small sizes.
# -DMOEPS=<moeps> -DTIMEOUT=<coreutils timeout or empty> -DWORK=<scratch directory>
include(${CMAKE_CURRENT_LIST_DIR}/script_util.cmake)
file(REMOVE_RECURSE ${WORK})
set(small --set env_contexts=300 --set samples_per_expert=16 --set expert_epochs=5 --set critic_epochs=5
          --set context_epochs=5 --set expert_hidden=8 --set critic_hidden=8 --set context_hidden=4)
set(args train --method diskill --task planar-reacher --set components=2 --set iterations=300 ${small} --seed 2
         --eval-every 4 --quiet --no-pictures)
execute_process(COMMAND ${MOEPS} ${args} --out ${WORK}/full RESULT_VARIABLE rc OUTPUT_VARIABLE out ERROR_VARIABLE err)
if(NOT rc EQUAL 0 OR NOT out MATCHES "Di-SkilL on planar-reacher: 2 expert")
  message(FATAL_ERROR "moeps train --method diskill failed (rc=${rc}): ${out}${err}")
endif()
foreach(f model.txt metrics.csv steps.log config.txt checkpoint.txt eval.json summary.json)
  if(NOT EXISTS ${WORK}/full/${f})
    message(FATAL_ERROR "moeps train --method diskill wrote no ${f}")
  endif()
endforeach()
file(READ ${WORK}/full/summary.json summary)
if(NOT summary MATCHES "\"method\":\"diskill\"" OR NOT summary MATCHES "\"env_samples\":9600")
  message(FATAL_ERROR "summary.json: expected method diskill and 300 x 2 x 16 = 9600 samples: ${summary}")
endif()

# SIGTERM part-way, then --resume with two threads: the same files as the uninterrupted run.
if(TIMEOUT)
  moeps_interrupt_run(cut_at ${TIMEOUT} ${WORK}/cut 300 Di-SkilL "0.4;0.2;0.8;1.6;0.1;3;6"
                      ${MOEPS} ${args} --checkpoint-every 7)
  file(REMOVE_RECURSE ${WORK}/cut3)
  file(COPY ${WORK}/cut/ DESTINATION ${WORK}/cut3)
  # A resume cannot change the config, the method or the task.
  execute_process(COMMAND ${MOEPS} train --out ${WORK}/cut --resume --method bbrl RESULT_VARIABLE rc OUTPUT_QUIET
                  ERROR_VARIABLE err)
  if(NOT rc EQUAL 2 OR NOT err MATCHES "--method = 'bbrl'.*trains with diskill")
    message(FATAL_ERROR "resume with another --method: expected exit 2 naming it, got rc=${rc}: ${err}")
  endif()
  execute_process(COMMAND ${MOEPS} train --out ${WORK}/cut --resume --task planar-reacher-reference
                  RESULT_VARIABLE rc OUTPUT_QUIET ERROR_VARIABLE err)
  if(NOT rc EQUAL 2 OR NOT err MATCHES "--task = 'planar-reacher-reference'.*trains 'planar-reacher'")
    message(FATAL_ERROR "resume with another --task: expected exit 2 naming it, got rc=${rc}: ${err}")
  endif()
  execute_process(COMMAND ${MOEPS} train --out ${WORK}/cut --resume --threads 2 --quiet --no-pictures
                  RESULT_VARIABLE rc OUTPUT_QUIET ERROR_VARIABLE err)
  if(NOT rc EQUAL 0 OR NOT err MATCHES "resuming .* \\(diskill on planar-reacher\\) at iteration")
    message(FATAL_ERROR "moeps train --resume of a Di-SkilL run failed (rc=${rc}): ${err}")
  endif()
  moeps_require_same_file(${WORK}/full/model.txt ${WORK}/cut/model.txt "resumed Di-SkilL model.txt")
  moeps_require_same_file(${WORK}/full/steps.log ${WORK}/cut/steps.log "resumed Di-SkilL steps.log")
  moeps_require_same_file(${WORK}/full/checkpoint.txt ${WORK}/cut/checkpoint.txt "resumed Di-SkilL checkpoint")
  moeps_require_same_csv_but_seconds(${WORK}/full/metrics.csv ${WORK}/cut/metrics.csv "resumed Di-SkilL metrics.csv")
  # --eval-every on a resume takes effect (it used to be ignored) and leaves the training as it was.
  execute_process(COMMAND ${MOEPS} train --out ${WORK}/cut3 --resume --eval-every 3 --quiet --no-pictures
                  RESULT_VARIABLE rc OUTPUT_QUIET ERROR_VARIABLE err)
  if(NOT rc EQUAL 0)
    message(FATAL_ERROR "moeps train --resume --eval-every 3 of a Di-SkilL run failed (rc=${rc}): ${err}")
  endif()
  moeps_require_same_file(${WORK}/full/model.txt ${WORK}/cut3/model.txt "Di-SkilL model.txt resumed with --eval-every 3")
  moeps_require_test_rows(${WORK}/cut3/metrics.csv 3 ${cut_at} 0 "Di-SkilL resumed with --eval-every 3")
endif()

# BBRL: one expert, no curriculum.
execute_process(COMMAND ${MOEPS} train --method bbrl --task planar-reacher --set iterations=20 ${small} --seed 2
                --eval-every 4 --quiet --no-pictures --out ${WORK}/bbrl
                RESULT_VARIABLE rc OUTPUT_VARIABLE out ERROR_VARIABLE err)
if(NOT rc EQUAL 0 OR NOT out MATCHES "BBRL on planar-reacher: 1 expert")
  message(FATAL_ERROR "moeps train --method bbrl failed (rc=${rc}): ${out}${err}")
endif()

# eval: the paper's protocol; SVSL's grid options are refused for these models.
execute_process(COMMAND ${MOEPS} eval --model ${WORK}/full/model.txt --task planar-reacher --contexts 60
                --json ${WORK}/eval.json RESULT_VARIABLE rc OUTPUT_VARIABLE out ERROR_VARIABLE err)
if(NOT rc EQUAL 0 OR NOT out MATCHES "test contexts 60: mean return" OR NOT EXISTS ${WORK}/eval.json)
  message(FATAL_ERROR "moeps eval of a Di-SkilL model failed (rc=${rc}): ${out}${err}")
endif()
execute_process(COMMAND ${MOEPS} eval --model ${WORK}/full/checkpoint.txt --task planar-reacher --contexts 60
                RESULT_VARIABLE rc OUTPUT_VARIABLE out2 ERROR_VARIABLE err)
if(NOT rc EQUAL 0 OR NOT out2 MATCHES "test contexts 60: mean return")
  message(FATAL_ERROR "moeps eval of a Di-SkilL checkpoint failed (rc=${rc}): ${out2}${err}")
endif()
execute_process(COMMAND ${MOEPS} eval --model ${WORK}/full/model.txt --task planar-reacher --grid 3
                RESULT_VARIABLE rc OUTPUT_QUIET ERROR_VARIABLE err)
if(NOT rc EQUAL 2 OR NOT err MATCHES "--grid/--draws.*--contexts")
  message(FATAL_ERROR "eval --grid of a Di-SkilL model: expected exit 2 naming --contexts, got rc=${rc}: ${err}")
endif()
file(READ ${WORK}/full/model.txt model)
string(LENGTH "${model}" length)
math(EXPR half "${length} / 2")
string(SUBSTRING "${model}" 0 ${half} cut_model)
file(WRITE ${WORK}/model_cut.txt "${cut_model}")
execute_process(COMMAND ${MOEPS} eval --model ${WORK}/model_cut.txt --task planar-reacher
                RESULT_VARIABLE rc OUTPUT_QUIET ERROR_VARIABLE err)
if(NOT rc EQUAL 3 OR NOT err MATCHES "model_cut.txt")
  message(FATAL_ERROR "eval of a truncated Di-SkilL model: expected exit 3 naming the file, got rc=${rc}: ${err}")
endif()

# A config file names its task (a run's config.txt does): without --task that task is trained, with another
# --task it is an error (exit 2, nothing written).
file(READ ${WORK}/full/config.txt cfg)
string(REPLACE "task = planar-reacher\n" "task = planar-reacher-reference\n" cfg "${cfg}")
file(WRITE ${WORK}/reference.cfg "${cfg}")
execute_process(COMMAND ${MOEPS} train --method diskill --config ${WORK}/reference.cfg --set iterations=2 --quiet
                        --no-pictures --out ${WORK}/from_config RESULT_VARIABLE rc OUTPUT_VARIABLE out ERROR_VARIABLE err)
if(NOT rc EQUAL 0 OR NOT out MATCHES "Di-SkilL on planar-reacher-reference: 2 expert")
  message(FATAL_ERROR "train --config naming planar-reacher-reference: expected that task, got rc=${rc}: ${out}${err}")
endif()
execute_process(COMMAND ${MOEPS} train --method diskill --config ${WORK}/reference.cfg --task planar-reacher
                        --out ${WORK}/bad RESULT_VARIABLE rc OUTPUT_QUIET ERROR_VARIABLE err)
if(NOT rc EQUAL 2 OR NOT err MATCHES "--task = 'planar-reacher'.*sets task = 'planar-reacher-reference'"
   OR EXISTS ${WORK}/bad)
  message(FATAL_ERROR "train --config (task planar-reacher-reference) --task planar-reacher: expected exit 2 "
                      "naming both and no output, got rc=${rc}: ${err}")
endif()

# report: both methods, the IQM table, the curves.
execute_process(COMMAND ${MOEPS} report ${WORK}/full ${WORK}/bbrl --out ${WORK}/report --reps 200
                RESULT_VARIABLE rc OUTPUT_VARIABLE out ERROR_VARIABLE err)
if(NOT rc EQUAL 0 OR NOT out MATCHES "bbrl +1 " OR NOT out MATCHES "diskill +1 " OR NOT EXISTS ${WORK}/report/report.csv)
  message(FATAL_ERROR "moeps report failed (rc=${rc}): ${out}${err}")
endif()
execute_process(COMMAND ${MOEPS} report ${WORK}/full --column nope --out ${WORK}/report2
                RESULT_VARIABLE rc OUTPUT_QUIET ERROR_VARIABLE err)
if(NOT rc EQUAL 3 OR NOT err MATCHES "'nope': is not in the header")
  message(FATAL_ERROR "report --column nope: expected exit 3 naming the column, got rc=${rc}: ${err}")
endif()

# Bad settings name the key, the value and the rule (exit 2), before anything is written.
foreach(case "--set;components=0;components = '0'" "--set;alpah=1;unknown Di-SkilL/BBRL config key 'alpah'; did you mean 'alpha'"
             "--set;curriculum=false;--method = 'diskill': the config has curriculum = false"
             "--set;expert_hidden=8,,8;expert_hidden" "--set;task=x;--set task")
  list(GET case 0 option)
  list(GET case 1 value)
  list(GET case 2 expect)
  execute_process(COMMAND ${MOEPS} train --method diskill --task planar-reacher ${option} ${value} --out ${WORK}/bad
                  RESULT_VARIABLE rc OUTPUT_QUIET ERROR_VARIABLE err)
  if(NOT rc EQUAL 2 OR NOT err MATCHES "${expect}" OR EXISTS ${WORK}/bad)
    message(FATAL_ERROR "train --method diskill ${option} ${value}: expected exit 2 matching '${expect}' and no "
                        "output directory, got rc=${rc}: ${err}")
  endif()
endforeach()
execute_process(COMMAND ${MOEPS} train --method xyz --out ${WORK}/bad RESULT_VARIABLE rc OUTPUT_QUIET ERROR_VARIABLE err)
if(NOT rc EQUAL 2 OR NOT err MATCHES "--method")
  message(FATAL_ERROR "train --method xyz: expected exit 2 naming --method, got rc=${rc}: ${err}")
endif()
