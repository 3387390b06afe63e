# ctest train_mpi_2ranks: a short `moeps train` as 2 MPI ranks gives the same model.txt as a single process.
# -DMOEPS=<moeps> -DMPIRUN="<mpirun -n 2 ...>" (a ;-list) -DWORK=<scratch directory>
include(${CMAKE_CURRENT_LIST_DIR}/script_util.cmake)
file(REMOVE_RECURSE ${WORK})
set(args train --set preset=planar-reacher-small
    --seed 5 --threads 2 --quiet --no-pictures)
execute_process(COMMAND ${MOEPS} ${args} --out ${WORK}/single RESULT_VARIABLE rc OUTPUT_VARIABLE out ERROR_VARIABLE err)
if(NOT rc EQUAL 0)
  message(FATAL_ERROR "single-process train failed (rc=${rc}): ${out} ${err}")
endif()
execute_process(COMMAND ${MPIRUN} ${MOEPS} ${args} --out ${WORK}/ranks2 RESULT_VARIABLE rc OUTPUT_VARIABLE out
                ERROR_VARIABLE err)
if(NOT rc EQUAL 0)
  message(FATAL_ERROR "2-rank train failed (rc=${rc}): ${out} ${err}")
endif()
moeps_require_same_file(${WORK}/single/model.txt ${WORK}/ranks2/model.txt "model.txt of the 2-rank run")
if(NOT out MATCHES "2 MPI ranks")
  message(FATAL_ERROR "the 2-rank run did not report 2 MPI ranks: ${out}")
endif()
message(STATUS "2-rank model.txt = single-process model.txt")

# Di-SkilL as 2 ranks: the same model and checkpoint as a single process.
set(dk train --method diskill --task planar-reacher --set components=2 --set iterations=8 --set env_contexts=200
    --set samples_per_expert=16 --set expert_epochs=5 --set critic_epochs=5 --set context_epochs=5 --seed 4
    --threads 2 --quiet --no-pictures)
execute_process(COMMAND ${MOEPS} ${dk} --out ${WORK}/dk_single RESULT_VARIABLE rc OUTPUT_VARIABLE out
                ERROR_VARIABLE err)
if(NOT rc EQUAL 0)
  message(FATAL_ERROR "single-process Di-SkilL train failed (rc=${rc}): ${out} ${err}")
endif()
execute_process(COMMAND ${MPIRUN} ${MOEPS} ${dk} --out ${WORK}/dk_ranks2 RESULT_VARIABLE rc OUTPUT_VARIABLE out
                ERROR_VARIABLE err)
if(NOT rc EQUAL 0 OR NOT out MATCHES "2 MPI ranks")
  message(FATAL_ERROR "2-rank Di-SkilL train failed or did not report 2 ranks (rc=${rc}): ${out} ${err}")
endif()
moeps_require_same_file(${WORK}/dk_single/model.txt ${WORK}/dk_ranks2/model.txt "Di-SkilL model.txt of the 2-rank run")
moeps_require_same_file(${WORK}/dk_single/checkpoint.txt ${WORK}/dk_ranks2/checkpoint.txt
                        "Di-SkilL checkpoint of the 2-rank run")
message(STATUS "Di-SkilL: 2-rank model.txt = single-process model.txt")

# The same for a MuJoCo task whose success flag travels with the outcome (beer pong), if this build has it.
execute_process(COMMAND ${MOEPS} backends OUTPUT_VARIABLE backends ERROR_QUIET)
if(backends MATCHES "mujoco +available")
  set(bp train --task beerpong --set components=1 --set iterations_per_component=20 --set prior_iterations=2
      --seed 3 --threads 1 --quiet --no-pictures --eval-every 10 --eval-grid 2 --eval-draws 3)
  execute_process(COMMAND ${MOEPS} ${bp} --out ${WORK}/bp_single RESULT_VARIABLE rc OUTPUT_VARIABLE out
                  ERROR_VARIABLE err)
  if(NOT rc EQUAL 0)
    message(FATAL_ERROR "single-process beerpong train failed (rc=${rc}): ${out} ${err}")
  endif()
  execute_process(COMMAND ${MPIRUN} ${MOEPS} ${bp} --out ${WORK}/bp_ranks2 RESULT_VARIABLE rc OUTPUT_VARIABLE out
                  ERROR_VARIABLE err)
  if(NOT rc EQUAL 0)
    message(FATAL_ERROR "2-rank beerpong train failed (rc=${rc}): ${out} ${err}")
  endif()
  moeps_require_same_file(${WORK}/bp_single/model.txt ${WORK}/bp_ranks2/model.txt "beerpong model.txt of the 2-rank run")
  message(STATUS "beerpong: 2-rank model.txt = single-process model.txt")
endif()
