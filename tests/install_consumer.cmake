# ctest install_consumer: install moeps into a scratch prefix, then, each as a separate CMake project with no
# special flags (FLAGS: a sanitized build's sanitizer flags, else empty):
#   1. tests/consumer against the install: find_package(moeps COMPONENTS core) with MuJoCo and MPI invisible
#      (with a shared moeps also NLopt, Ipopt, Ceres), build, run; every installed header compiled on its own;
#   2. tests/consumer against the build tree (moeps_DIR = the build dir), build, run;
#   3. examples/ against the install: build, run every example (its ctest).
# Inputs: BUILD, SOURCE, FLAGS, CXX, SHARED (ON/OFF).
set(prefix ${BUILD}/install-test)
file(REMOVE_RECURSE ${prefix} ${BUILD}/consumer-build ${BUILD}/consumer-build-tree ${BUILD}/examples-build)

function(run what)
  execute_process(COMMAND ${ARGN} RESULT_VARIABLE rc OUTPUT_VARIABLE out ERROR_VARIABLE err)
  if(NOT rc EQUAL 0)
    message(FATAL_ERROR "${what} failed (${rc}):\n${out}\n${err}")
  endif()
  set(last_output "${out}" PARENT_SCOPE)
endfunction()

run("cmake --install" ${CMAKE_COMMAND} --install ${BUILD} --prefix ${prefix})
foreach(internal models/kernels.h solvers/ipopt_util.h solvers/nlopt_backend.h solvers/projected_gradient.h validation/primal.h)
  if(EXISTS ${prefix}/include/moeps/${internal})
    message(FATAL_ERROR "internal header installed: ${internal}")
  endif()
endforeach()

set(common -DCMAKE_BUILD_TYPE=Release -DCMAKE_CXX_COMPILER=${CXX})
if(FLAGS)
  list(APPEND common "-DCMAKE_CXX_FLAGS=${FLAGS}" "-DCMAKE_EXE_LINKER_FLAGS=${FLAGS}")
endif()
set(hidden -DCMAKE_DISABLE_FIND_PACKAGE_mujoco=ON -DCMAKE_DISABLE_FIND_PACKAGE_MPI=ON)
if(SHARED)
  list(APPEND hidden -DCMAKE_DISABLE_FIND_PACKAGE_NLopt=ON -DCMAKE_DISABLE_FIND_PACKAGE_Ceres=ON
       -DCMAKE_DISABLE_FIND_PACKAGE_PkgConfig=ON)
endif()

# 1. core alone, against the install
run("configuring tests/consumer (install)" ${CMAKE_COMMAND} -S ${SOURCE}/tests/consumer -B ${BUILD}/consumer-build
    -DCMAKE_PREFIX_PATH=${prefix} -DCHECK_HEADERS=ON ${common} ${hidden})
run("building tests/consumer (install)" ${CMAKE_COMMAND} --build ${BUILD}/consumer-build)
run("running tests/consumer (install)" ${BUILD}/consumer-build/consumer)
message(STATUS "install: ${last_output}")

# 2. core alone, against the build tree
run("configuring tests/consumer (build tree)" ${CMAKE_COMMAND} -S ${SOURCE}/tests/consumer
    -B ${BUILD}/consumer-build-tree -Dmoeps_DIR=${BUILD} ${common} ${hidden})
run("building tests/consumer (build tree)" ${CMAKE_COMMAND} --build ${BUILD}/consumer-build-tree)
run("running tests/consumer (build tree)" ${BUILD}/consumer-build-tree/consumer)
message(STATUS "build tree: ${last_output}")

# 3. the examples, against the install
run("configuring examples/" ${CMAKE_COMMAND} -S ${SOURCE}/examples -B ${BUILD}/examples-build
    -DCMAKE_PREFIX_PATH=${prefix} ${common})
run("building examples/" ${CMAKE_COMMAND} --build ${BUILD}/examples-build)
run("running the examples" ${CMAKE_COMMAND} -E chdir ${BUILD}/examples-build ${CMAKE_CTEST_COMMAND} -V)
message(STATUS "${last_output}")
