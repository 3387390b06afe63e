# ctest cli_bad_input: a corpus of bad inputs to `moeps` (command line, config files, model files, checkpoints,
# a model for another task, unwritable outputs). Each case checks the exit code (2 usage, 3 bad input data, 1 a
# write failed) and that stderr names the field and the value (a regular expression). All cases run; the test
# fails at the end listing every case that did not hold.
# -DMOEPS=<moeps executable> -DDATA=<tests/bad_input> -DWORK=<scratch directory>
file(REMOVE_RECURSE ${WORK})
file(MAKE_DIRECTORY ${WORK})
# The data files relative to ${WORK}, where the commands run (the messages show paths whole; relative ones keep
# the expected messages short).
file(RELATIVE_PATH DATA ${WORK} ${DATA})
set(failed "")
set(cases 0)

# expect(NAME RC REGEX ARGS...): moeps ARGS exits with RC and its stderr matches REGEX.
function(expect name rc regex)
  math(EXPR n "${cases} + 1")
  set(cases ${n} PARENT_SCOPE)
  execute_process(COMMAND ${MOEPS} ${ARGN} WORKING_DIRECTORY ${WORK} RESULT_VARIABLE got OUTPUT_VARIABLE out
                  ERROR_VARIABLE err TIMEOUT 60)
  if(NOT got STREQUAL "${rc}" OR NOT err MATCHES "${regex}")
    string(SUBSTRING "${err}" 0 400 shown)
    message(STATUS "FAILED ${name}: expected exit ${rc} and /${regex}/, got exit ${got}: ${shown}")
    set(failed "${failed} ${name}" PARENT_SCOPE)
  endif()
endfunction()

# A small run gives a model and a checkpoint (under a second).
set(small --set preset=planar-reacher-small --set components=2 --set iterations_per_component=10
          --set prior_iterations=2 --no-pictures --quiet)
execute_process(COMMAND ${MOEPS} train --out ${WORK}/run ${small} RESULT_VARIABLE rc OUTPUT_QUIET ERROR_VARIABLE err)
if(NOT rc EQUAL 0)
  message(FATAL_ERROR "the small training failed (exit ${rc}): ${err}")
endif()
set(model ${WORK}/run/model.txt)
file(READ ${WORK}/run/checkpoint.txt ckpt)

# ---------------------------------------------------------------- command line (exit 2)
expect(grid_wrap 2 "--grid.*4294967301" eval --model ${model} --grid 4294967301)
expect(grid_draws_product 2 "--grid = 30, --draws = 2386093" eval --model ${model} --grid 30 --draws 2386093)
expect(dim_wrap 2 "--dim.*4294967299" optimize --dim 4294967299)
expect(threads_absurd 2 "--threads.*1000" train --out ${WORK}/t_threads --threads 1000)
expect(threads_absurd_eval 2 "--threads.*100000" eval --model ${model} --threads 100000)
expect(threads_zero_bench 2 "--threads.*0" bench rollouts --threads 0)
expect(out_repeated 2 "--out" train --out ${WORK}/a --out ${WORK}/b)
expect(grid_repeated 2 "--grid" eval --model ${model} --grid 3 --grid=4)
expect(unknown_option 2 "--bogus" optimize --bogus 1)
expect(unknown_command 2 "frobnicate" frobnicate)
expect(missing_value 2 "--model" eval --model)
expect(set_no_equals 2 "--set = 'noequals'" train --out ${WORK}/t_set1 --set noequals)
expect(set_duplicate_key 2 "--set alpha = '0.2'.*alpha=0.1" train --out ${WORK}/t_set2 --set alpha=0.1 --set alpha=0.2)
expect(set_preset_after_set 2 "--set preset = 'planar-reacher'.*first --set" train --out ${WORK}/t_set3
       --set alpha=0.1 --set preset=planar-reacher)
expect(set_preset_empty 2 "--set preset = ''" train --out ${WORK}/t_set4 --set preset=)
expect(set_unknown_key 2 "bogus_key" train --out ${WORK}/t_set5 --set bogus_key=1)
expect(set_bad_value 2 "alpha.*abc" train --out ${WORK}/t_set6 --set alpha=abc)
expect(set_components_wrap 2 "components.*4294967297" train --out ${WORK}/t_set7 --set preset=planar-reacher-small
       --set components=4294967297)
expect(set_threads_absurd 2 "threads.*1000" train --out ${WORK}/t_set8 --set threads=1000)
expect(set_seed_and_seed 2 "--set seed = '1'.*--seed" train --out ${WORK}/t_set9 --set seed=1 --seed 2)
expect(seed_negative 2 "--seed.*-1" train --out ${WORK}/t_seed --seed=-1)
expect(seed_not_number 2 "--seed.*abc" eval --model ${model} --seed abc)
expect(resume_with_set 2 "--resume" train --out ${WORK}/run --resume --set alpha=0.1)
expect(out_exists 2 "--out = 'run'.*already holds a run" train --out run ${small})
expect(task_unknown 2 "--task = 'nosuch'" eval --model ${model} --task nosuch)
expect(function_unknown 2 "--function.*cubic" optimize --function cubic)
expect(solver_unknown 2 "--solver.*bogus" optimize --solver bogus)
expect(kl_zero 2 "--kl = 0" optimize --kl 0)
expect(kl_tiny_negative 2 "--kl = -1e-09: must be finite" optimize --kl -1e-9)
expect(sigma0_nan 2 "--sigma0.*nan" optimize --sigma0 nan)
expect(draws_zero 2 "--draws.*0" eval --model ${model} --draws 0)
expect(checkpoint_every_negative 2 "--checkpoint-every.*-5" train --out ${WORK}/t_ce --checkpoint-every -5)
expect(repeats_absurd 2 "--repeats.*0" bench duals --repeats 0)
expect(out_line_break 2 "--out = 'a" eval --model ${model} --out "a\nb")
# An empty --out would write the run into the filesystem root.
execute_process(COMMAND ${MOEPS} train --out "" WORKING_DIRECTORY ${WORK} RESULT_VARIABLE got ERROR_VARIABLE err
                OUTPUT_QUIET)
math(EXPR cases "${cases} + 1")
if(NOT got EQUAL 2 OR NOT err MATCHES "--out = ''")
  message(STATUS "FAILED out_empty: got exit ${got}: ${err}")
  set(failed "${failed} out_empty")
endif()
# A huge value is not echoed whole.
string(REPEAT "x" 100000 huge)
execute_process(COMMAND ${MOEPS} eval --model ${model} --task ${huge} WORKING_DIRECTORY ${WORK} RESULT_VARIABLE got
                ERROR_VARIABLE err OUTPUT_QUIET)
math(EXPR cases "${cases} + 1")
string(LENGTH "${err}" len)
if(NOT got EQUAL 2 OR NOT err MATCHES "--task = 'x+\\.\\.\\. \\(100000 characters\\)" OR len GREATER 1000)
  string(SUBSTRING "${err}" 0 300 shown)
  message(STATUS "FAILED huge_value: got exit ${got}, ${len} characters: ${shown}")
  set(failed "${failed} huge_value")
endif()
execute_process(COMMAND ${MOEPS} train --out ${WORK}/t_huge --set alpha=${huge} WORKING_DIRECTORY ${WORK}
                RESULT_VARIABLE got ERROR_VARIABLE err OUTPUT_QUIET)
math(EXPR cases "${cases} + 1")
string(LENGTH "${err}" len)
if(NOT got EQUAL 2 OR NOT err MATCHES "alpha.*x+\\.\\.\\. \\(100000 characters\\)" OR len GREATER 1000)
  string(SUBSTRING "${err}" 0 300 shown)
  message(STATUS "FAILED huge_set_value: got exit ${got}, ${len} characters: ${shown}")
  set(failed "${failed} huge_set_value")
endif()

file(WRITE ${WORK}/huge.cfg "alpha = ${huge}\n")
execute_process(COMMAND ${MOEPS} train --out ${WORK}/t_hugecfg --config ${WORK}/huge.cfg WORKING_DIRECTORY ${WORK}
                RESULT_VARIABLE got ERROR_VARIABLE err OUTPUT_QUIET)
math(EXPR cases "${cases} + 1")
string(LENGTH "${err}" len)
if(NOT got EQUAL 3 OR NOT err MATCHES "alpha.*x+\\.\\.\\. \\([0-9]+ characters\\)" OR len GREATER 1000)
  string(SUBSTRING "${err}" 0 300 shown)
  message(STATUS "FAILED huge_config_value: got exit ${got}, ${len} characters: ${shown}")
  set(failed "${failed} huge_config_value")
endif()

# A file path is not shortened (a long value is, above; a path only past 4,096 characters): the message names
# the whole file, whether the option's check or the model reader's finds the fault.
set(longdir ${WORK}/a_directory_whose_name_alone_is_longer_than_sixty_characters_for_this_check)
file(MAKE_DIRECTORY ${longdir})
file(READ ${model} model_text)
string(SUBSTRING "${model_text}" 0 200 model_cut)
file(WRITE ${longdir}/model_cut.txt "${model_cut}")
# (A cut keeps the first 60 characters, so the file name at the end shows only if nothing was cut.)
set(longdir_re "/a_directory_whose_name_alone_is_longer_than_sixty_characters_for_this_check")
expect(long_path_missing 3 "--model = '[^']*${longdir_re}/nosuch\\.txt': No such file" eval --model ${longdir}/nosuch.txt)
expect(long_path_truncated 3 "${longdir_re}/model_cut\\.txt: line" eval --model ${longdir}/model_cut.txt)

# ---------------------------------------------------------------- missing files, directories (exit 3)
file(MAKE_DIRECTORY ${WORK}/adir)
expect(config_is_directory 3 "--config = 'adir': adir: is a directory" train --out ${WORK}/t_cd --config adir)
expect(model_is_directory 3 "--model = 'adir': adir: is a directory" eval --model adir)
expect(validate_model_is_directory 3 "--model = 'adir': adir: is a directory" validate --model adir)
expect(config_missing 3 "--config = 'nosuch.cfg': No such file" train --out ${WORK}/t_cm --config nosuch.cfg)
expect(model_missing 3 "--model = 'nosuch.txt': No such file" eval --model nosuch.txt)
expect(resume_without_checkpoint 3 "adir/checkpoint.txt.*No such file" train --out adir --resume)
# A finished run whose checkpoint was removed: the message says so and how to evaluate its model.
file(MAKE_DIRECTORY ${WORK}/finished)
file(COPY ${WORK}/${DATA}/model_good.txt DESTINATION ${WORK}/finished)
file(RENAME ${WORK}/finished/model_good.txt ${WORK}/finished/model.txt)
file(WRITE ${WORK}/finished/config.txt "# moeps SVSL config\ntask = planar-reacher-reference\n")
expect(resume_finished_run 3 "finished/checkpoint.txt': No such file or directory; '.*finished/model.txt' is there: the run finished and its checkpoint was removed.*moeps eval --model .*finished/model.txt --task planar-reacher-reference evaluates it" train --out ${WORK}/finished --resume)
file(MAKE_DIRECTORY ${WORK}/adir/sub/checkpoint.txt)
expect(resume_checkpoint_is_directory 3 "--resume = '.*adir/sub/checkpoint.txt': .*is a directory" train --out adir/sub --resume)

# ---------------------------------------------------------------- config files (exit 3)
expect(config_unknown_key 3 "bogus_key" train --out ${WORK}/c1
       --set preset=planar-reacher-small --config ${DATA}/config_unknown_key.cfg)
expect(config_alpha_not_number 3 "alpha.*abc" train --out ${WORK}/c2
       --set preset=planar-reacher-small --config ${DATA}/config_alpha_not_number.cfg)
expect(config_components_wrap 3 "components.*4294967297" train --out ${WORK}/c3
       --set preset=planar-reacher-small --config ${DATA}/config_components_wrap.cfg)
expect(config_iterations_huge 3 "iterations_per_component.*1073741824" train --out ${WORK}/c4
       --set preset=planar-reacher-small --config ${DATA}/config_iterations_huge.cfg)
expect(config_no_equals 3 "alpha 1" train --out ${WORK}/c5
       --set preset=planar-reacher-small --config ${DATA}/config_no_equals.cfg)
expect(config_epsilon_negative 3 "epsilon_component.*-0.1" train --out ${WORK}/c6
       --set preset=planar-reacher-small --config ${DATA}/config_epsilon_negative.cfg)
expect(config_solver_unknown 3 "solver.*bogus" train --out ${WORK}/c7
       --set preset=planar-reacher-small --config ${DATA}/config_solver_unknown.cfg)
# --set solver= names the key the user wrote, for every method.
foreach(method svsl hireps ladips)
  expect(set_solver_unknown_${method} 2 "^moeps: error: solver = 'bogus': must be one of exact, nlopt, ipopt"
         train --method ${method} --out ${WORK}/solver_${method} --set solver=bogus)
endforeach()
expect(config_threads_huge 3 "threads.*1000" train --out ${WORK}/c8
       --set preset=planar-reacher-small --config ${DATA}/config_threads_huge.cfg)
expect(config_alpha_overflow 3 "alpha.*1e999" train --out ${WORK}/c9
       --set preset=planar-reacher-small --config ${DATA}/config_alpha_overflow.cfg)
expect(config_beta_nan 3 "beta.*nan" train --out ${WORK}/c10
       --set preset=planar-reacher-small --config ${DATA}/config_beta_nan.cfg)
expect(config_duplicate_key 3 "alpha.*0.002" train --out ${WORK}/c11
       --set preset=planar-reacher-small --config ${DATA}/config_duplicate_key.cfg)
expect(config_bool_bad 3 "use_responsibilities.*maybe" train --out ${WORK}/c12
       --set preset=planar-reacher-small --config ${DATA}/config_bool_bad.cfg)
expect(config_epsilon_absurd 3 "epsilon_context.*1e.?300" train --out ${WORK}/c13
       --set preset=planar-reacher-small --config ${DATA}/config_epsilon_absurd.cfg)
expect(config_components_negative 3 "components.*-3" train --out ${WORK}/c14
       --set preset=planar-reacher-small --config ${DATA}/config_components_negative.cfg)

# ---------------------------------------------------------------- model files (exit 3)
expect(model_empty 3 "model_empty.txt" eval --model ${DATA}/model_empty.txt)
expect(model_garbage 3 "moeps-mixture|this is not a model" eval --model ${DATA}/model_garbage.txt)
expect(model_truncated 3 "model_truncated.txt.*(component|expert|truncated|end of file)" eval
       --model ${DATA}/model_truncated.txt)
expect(model_components_mismatch 3 "component" eval --model ${DATA}/model_components_mismatch.txt)
expect(model_cholesky_upper 3 "context_cholesky.*0.5" eval --model ${DATA}/model_cholesky_upper.txt)
expect(model_nan 3 "context_mean.*nan" eval --model ${DATA}/model_nan.txt)
expect(model_dim_wrap 3 "parameter_dim.*4294967306" eval --model ${DATA}/model_dim_wrap.txt)
expect(model_version_unknown 3 "version 99" eval --model ${DATA}/model_version_unknown.txt)
# A planar model evaluated on the MuJoCo reacher; in a build without MuJoCo the task is refused first (exit 2,
# the same code and wording as a solver backend that is not built).
execute_process(COMMAND ${MOEPS} backends OUTPUT_VARIABLE backends)
if(backends MATCHES "mujoco +available")
  expect(model_other_task 3 "--model = '.*model_good.txt': .*does not fit --task = 'reacher5-sparse'" eval
         --model ${DATA}/model_good.txt --task reacher5-sparse --grid 2)
else()
  expect(task_not_built 2 "--task = 'reacher5-sparse': not built into this moeps" eval
         --model ${DATA}/model_good.txt --task reacher5-sparse --grid 2)
endif()
expect(replay_task_without_replay 2 "--task = 'planar-reacher': replay is written for the beer-pong tasks" replay
       --model ${DATA}/model_good.txt --task planar-reacher --context 5,0 --out ${WORK}/replay_planar)
expect(replay_no_context 2 "--context is required" replay --model ${DATA}/model_good.txt --out ${WORK}/replay_nc)
expect(train_eval_grid_zero 2 "--eval-grid" train --out ${WORK}/eg0 --eval-grid 0)
expect(train_eval_too_many 2 "--eval-grid\\^2 \\* --eval-draws = 100000000 rollouts" train --out ${WORK}/eg1
       --eval-grid 1000 --eval-draws 100)
if(backends MATCHES "mujoco +available")
  expect(replay_model_other_task 3 "does not fit --task = 'beerpong'" replay --model ${DATA}/model_good.txt
         --task beerpong --context 0,-1.7 --out ${WORK}/replay_other)
  # Table tennis (model_table_tennis.txt: a valid 2-component model of its sizes): three context values for
  # four, a component the model does not have, a planar-reacher model.
  expect(replay_tt_context_count 2 "--context = '-0.7,0,-0.7': must hold 4 comma-separated numbers" replay
         --model ${DATA}/model_table_tennis.txt --task table-tennis-4d --context -0.7,0,-0.7 --out ${WORK}/replay_tt1)
  expect(replay_tt_context_not_number 2 "--context\\[3\\] = 'abc'" replay --model ${DATA}/model_table_tennis.txt
         --task table-tennis-4d --context -0.7,0,-0.7,abc --out ${WORK}/replay_tt2)
  expect(replay_tt_component_range 2 "--component = 2: the model has 2 components \\(0..1\\)" replay
         --model ${DATA}/model_table_tennis.txt --task table-tennis-4d --context -0.7,0,-0.7,0 --component 2
         --out ${WORK}/replay_tt3)
  expect(replay_tt_model_other_task 3 "does not fit --task = 'table-tennis-4d'" replay
         --model ${DATA}/model_good.txt --task table-tennis-4d --context -0.7,0,-0.7,0 --out ${WORK}/replay_tt4)
endif()
foreach(solver nlopt ipopt)
  if(NOT backends MATCHES "${solver} +available")
    expect(solver_${solver}_not_built 2 "--solver = '${solver}': not built into this moeps" optimize --solver ${solver})
    expect(set_solver_${solver}_not_built 2 "--set solver = '${solver}': not built into this moeps" train
           --out ${WORK}/nb_${solver} --set solver=${solver})
  endif()
endforeach()

# ---------------------------------------------------------------- checkpoints (exit 3)
# Truncated, and one digit of the iteration counter / the embedded config altered: refused, naming the line.
foreach(kind truncated iteration config)
  file(REMOVE_RECURSE ${WORK}/k_${kind})
  file(MAKE_DIRECTORY ${WORK}/k_${kind})
  if(kind STREQUAL truncated)
    string(LENGTH "${ckpt}" len)
    math(EXPR half "${len} / 2")
    string(SUBSTRING "${ckpt}" 0 ${half} text)
    set(regex "checkpoint.txt.*(truncated|line|end of file)")
  elseif(kind STREQUAL iteration)
    string(REGEX REPLACE "\niteration ([0-9]+)" "\niteration 1\\1" text "${ckpt}")
    set(regex "checkpoint.txt.*(line|checksum|iteration)")
  else()
    string(REPLACE "\nalpha = 0.0001" "\nalpha = 0.0002" text "${ckpt}")
    set(regex "checkpoint.txt.*(line|checksum|alpha)")
  endif()
  if(text STREQUAL ckpt)
    message(STATUS "FAILED checkpoint_${kind}: the test could not alter the checkpoint (format changed?)")
    set(failed "${failed} checkpoint_${kind}")
  endif()
  file(WRITE ${WORK}/k_${kind}/checkpoint.txt "${text}")
  expect(checkpoint_${kind} 3 "${regex}" train --out ${WORK}/k_${kind} --resume)
endforeach()
# A run of planar-reacher-reference resumed as planar-reacher: refused naming both (without --task a resume
# takes the checkpoint's task).
execute_process(COMMAND ${MOEPS} train --out ${WORK}/ref --task planar-reacher-reference ${small}
                RESULT_VARIABLE rc OUTPUT_QUIET ERROR_QUIET)
expect(resume_other_task 3 "written for task planar-reacher-reference, not planar-reacher" train --out ${WORK}/ref
       --resume --task planar-reacher)

# eval reads a run's checkpoint as its model: a finished run's checkpoint gives the numbers of its model.txt; a
# damaged checkpoint or one of another task is refused like a resume would refuse it. (Long paths are shortened
# in messages, so the patterns do not rely on a file name.)
foreach(src model checkpoint)
  execute_process(COMMAND ${MOEPS} eval --model ${WORK}/run/${src}.txt --grid 4 --draws 3 --json ${WORK}/e_${src}.json
                  RESULT_VARIABLE rc OUTPUT_QUIET ERROR_VARIABLE err)
  if(NOT rc EQUAL 0)
    message(STATUS "FAILED eval_of_${src}: exit ${rc}: ${err}")
    set(failed "${failed} eval_of_${src}")
  endif()
endforeach()
file(READ ${WORK}/e_model.json from_model)
file(READ ${WORK}/e_checkpoint.json from_checkpoint)
if(NOT from_model STREQUAL from_checkpoint OR from_model STREQUAL "")
  message(STATUS "FAILED eval_checkpoint_equals_model: '${from_model}' vs '${from_checkpoint}'")
  set(failed "${failed} eval_checkpoint_equals_model")
endif()
expect(eval_checkpoint_damaged 3 "checksum mismatch: the file was altered or damaged" eval
       --model ${WORK}/k_iteration/checkpoint.txt)
expect(eval_checkpoint_other_task 3 "written for task planar-reacher-reference, not planar-reacher" eval
       --model ${WORK}/ref/checkpoint.txt)
# --exclude-last needs a second component to keep.
execute_process(COMMAND ${MOEPS} train --out ${WORK}/one --set preset=planar-reacher-small --set components=1
                --set iterations_per_component=5 --set prior_iterations=2 --no-pictures --quiet
                RESULT_VARIABLE rc OUTPUT_QUIET ERROR_QUIET)
expect(exclude_last_single 3 "--exclude-last: the model '.*' has 1 component; nothing would be left" eval
       --model ${WORK}/one/model.txt --exclude-last)

# moeps curves: a run without the column, a torn metrics.csv, no --run.
file(MAKE_DIRECTORY ${WORK}/noeval ${WORK}/torn)
file(WRITE ${WORK}/noeval/metrics.csv "iteration,env_samples,test_reward\n1,10,\n2,20,\n")
expect(curves_no_test_column 3 "noeval/metrics.csv column test_reward = \\(no values\\).*--eval-every" curves
       --run noeval --out ${WORK}/curves_noeval)
file(WRITE ${WORK}/torn/metrics.csv "iteration,env_samples,test_reward\n1,10,-2\n2,2x0,-1\n")
expect(curves_bad_number 3 "torn/metrics.csv:3 env_samples = '2x0'" curves --run torn --out ${WORK}/curves_torn)
expect(curves_no_run 2 "--run is required" curves --out ${WORK}/curves_none)

# ---------------------------------------------------------------- outputs that cannot be written (exit 1)
file(WRITE ${WORK}/afile "not a directory\n")
expect(out_under_file 1 "afile/sub.*Not a directory" train --out afile/sub ${small})
expect(json_under_file 1 "afile/x.json.*Not a directory" eval --model ${model} --grid 2 --draws 1 --json afile/x.json)
expect(json_is_directory 1 "adir.*(Is a directory|rename)" eval --model ${model} --grid 2 --draws 1 --json adir)
# The environment's choice of kernel copy: an unknown value is a usage error before anything runs.
math(EXPR cases "${cases} + 1")
execute_process(COMMAND ${CMAKE_COMMAND} -E env MOEPS_KERNELS=sse9 ${MOEPS} train --out ${WORK}/kernels ${small}
                RESULT_VARIABLE got ERROR_VARIABLE err OUTPUT_QUIET TIMEOUT 60)
if(NOT got STREQUAL "2" OR NOT err MATCHES "MOEPS_KERNELS = sse9: must be baseline or avx2" OR EXISTS ${WORK}/kernels)
  message(STATUS "FAILED moeps_kernels_env: expected exit 2, the variable named and no run directory, got exit ${got}: ${err}")
  set(failed "${failed} moeps_kernels_env")
endif()
math(EXPR cases "${cases} + 1")
file(GLOB_RECURSE tmps ${WORK}/*.tmp)
if(tmps)
  message(STATUS "FAILED no_tmp_left: ${tmps}")
  set(failed "${failed} no_tmp_left")
endif()

if(failed)
  message(FATAL_ERROR "cli_bad_input: ${cases} cases, failed:${failed}")
endif()
message(STATUS "cli_bad_input: ${cases} cases, all held")
