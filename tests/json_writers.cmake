# ctest json_writers: every JSON file the benchmarks write is valid JSON (CMake's own JSON parser reads it
# back) with the expected fields. Arguments: -DMOEPS=<the moeps executable> -DWORK=<scratch folder>
# [-DMUJOCO=ON]. The library's writers (SkillEvalReport::Json, common/json.h) are checked in test_io.
file(REMOVE_RECURSE ${WORK})
file(MAKE_DIRECTORY ${WORK})

function(check_json name field)
  execute_process(COMMAND ${MOEPS} ${ARGN} RESULT_VARIABLE rc OUTPUT_VARIABLE out ERROR_VARIABLE err)
  if(NOT rc EQUAL 0 AND NOT rc EQUAL 1)
    message(FATAL_ERROR "moeps ${ARGN}: exit ${rc}: ${out}${err}")
  endif()
  file(READ ${WORK}/${name}.json text)
  string(JSON value ERROR_VARIABLE json_err GET "${text}" ${field})
  if(json_err)
    message(FATAL_ERROR "${name}.json is not valid JSON with '${field}': ${json_err}\n${text}")
  endif()
  if(text MATCHES "nan|inf")
    message(FATAL_ERROR "${name}.json holds a non-finite number written as text:\n${text}")
  endif()
  message(STATUS "${name}.json: valid, ${field} = ${value}")
endfunction()

check_json(step "0;kl" bench step --repeats 1 --json ${WORK}/step.json)
check_json(duals "0;eta" bench duals --repeats 1 --json ${WORK}/duals.json)
check_json(reacher_optimum "contexts;0;reward" bench reacher-optimum --grid 2 --starts 1 --budget 100
           --json ${WORK}/reacher_optimum.json)
if(MUJOCO)
  check_json(rollouts "overhead" bench rollouts --episodes 4 --repeats 1 --threads 1 --json ${WORK}/rollouts.json)
endif()
