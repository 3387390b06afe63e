cmake_minimum_required(VERSION 3.16)
project(moeps VERSION 0.1.0 LANGUAGES CXX
        DESCRIPTION "Mixture-of-experts policy search: MORE/REPS solvers and versatile skill libraries")

include(CMakeDependentOption)
include(FeatureSummary)
include(GNUInstallDirs)
include(CMakePackageConfigHelpers)

if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_POSITION_INDEPENDENT_CODE ON)

# ---------------------------------------------------------------- dependencies
find_package(Eigen3 3.3 REQUIRED NO_MODULE)
set_package_properties(Eigen3 PROPERTIES TYPE REQUIRED PURPOSE "all linear algebra")
find_package(Threads REQUIRED)
# JSON writers (common/json.h, header-only; used by the library's writers, the CLI and the benchmarks, never
# by a public header, so consumers do not need it).
find_package(nlohmann_json 3.9 REQUIRED)
set_package_properties(nlohmann_json PROPERTIES TYPE REQUIRED PURPOSE "every JSON file (Debian nlohmann-json3-dev)")

find_package(NLopt QUIET CONFIG)
set_package_properties(NLopt PROPERTIES TYPE RECOMMENDED PURPOSE "L-BFGS (and other) dual solver backend")
find_package(PkgConfig QUIET)
if(PkgConfig_FOUND)
  pkg_check_modules(IPOPT QUIET IMPORTED_TARGET ipopt)
endif()
add_feature_info(Ipopt IPOPT_FOUND "interior-point dual solver backend and the primal validation solves")
find_package(Ceres QUIET)
set_package_properties(Ceres PROPERTIES TYPE RECOMMENDED PURPOSE "robust / concave surrogate fitting")
find_package(mujoco QUIET)
set_package_properties(mujoco PROPERTIES TYPE OPTIONAL PURPOSE "MuJoCo 2.2 simulated tasks")
find_package(MPI QUIET COMPONENTS CXX)
set_package_properties(MPI PROPERTIES TYPE OPTIONAL PURPOSE "rollouts distributed over processes (mpirun)")

option(MOEPS_WITH_NLOPT "Build the NLopt dual-solver backend" ${NLopt_FOUND})
option(MOEPS_WITH_IPOPT "Build the Ipopt dual-solver backend" ${IPOPT_FOUND})
option(MOEPS_WITH_CERES "Build the Ceres surrogate fitter" ${Ceres_FOUND})
option(MOEPS_WITH_MUJOCO "Build the MuJoCo tasks" ${mujoco_FOUND})
option(MOEPS_WITH_MPI "Build the MPI-distributed rollouts" ${MPI_CXX_FOUND})
option(BUILD_TESTING "Build the Boost.Test suite" ON)
option(MOEPS_NATIVE_ARCH "Compile for this machine's instruction set (-march=native; AVX2/FMA make the fits ~2x faster). \
Applied PUBLIC so every user of moeps::moeps compiles Eigen with the same alignment." ON)
option(MOEPS_BUILD_BENCH "Build the benchmarks into the moeps executable" ON)
add_feature_info(MOEPS_WITH_NLOPT MOEPS_WITH_NLOPT "NLopt backend")
add_feature_info(MOEPS_WITH_IPOPT MOEPS_WITH_IPOPT "Ipopt backend")
add_feature_info(MOEPS_WITH_CERES MOEPS_WITH_CERES "Ceres surrogate fitter")
add_feature_info(MOEPS_WITH_MUJOCO MOEPS_WITH_MUJOCO "MuJoCo tasks")
add_feature_info(MOEPS_WITH_MPI MOEPS_WITH_MPI "MPI-distributed rollouts")
add_feature_info(MOEPS_NATIVE_ARCH MOEPS_NATIVE_ARCH "-march=native")

foreach(b NLOPT IPOPT CERES MUJOCO MPI)
  if(MOEPS_WITH_${b})
    set(MOEPS_HAVE_${b} 1)
  else()
    set(MOEPS_HAVE_${b} 0)
  endif()
endforeach()
if(MOEPS_WITH_NLOPT AND NOT NLopt_FOUND)
  message(FATAL_ERROR "MOEPS_WITH_NLOPT=ON but NLopt was not found (apt-get install libnlopt-cxx-dev)")
endif()
if(MOEPS_WITH_IPOPT AND NOT IPOPT_FOUND)
  message(FATAL_ERROR "MOEPS_WITH_IPOPT=ON but pkg-config found no 'ipopt' (apt-get install coinor-libipopt-dev)")
endif()
if(MOEPS_WITH_CERES AND NOT Ceres_FOUND)
  message(FATAL_ERROR "MOEPS_WITH_CERES=ON but Ceres was not found (apt-get install libceres-dev)")
endif()
if(MOEPS_WITH_MUJOCO AND NOT mujoco_FOUND)
  message(FATAL_ERROR "MOEPS_WITH_MUJOCO=ON but MuJoCo was not found (apt-get install libmujoco-dev libqhull-dev)")
endif()
if(MOEPS_WITH_MPI AND NOT MPI_CXX_FOUND)
  message(FATAL_ERROR "MOEPS_WITH_MPI=ON but MPI (C++) was not found (apt-get install libopenmpi-dev openmpi-bin)")
endif()

# Headers are included as "moeps/<folder>/<file>.h". In the build tree that prefix is a link to the
# source root; installed, it is a real directory.
set(MOEPS_BUILD_INCLUDE ${PROJECT_BINARY_DIR}/include)
file(MAKE_DIRECTORY ${MOEPS_BUILD_INCLUDE})
if(NOT EXISTS ${MOEPS_BUILD_INCLUDE}/moeps)
  file(CREATE_LINK ${PROJECT_SOURCE_DIR} ${MOEPS_BUILD_INCLUDE}/moeps SYMBOLIC)
endif()
configure_file(cmake/config.h.in ${MOEPS_BUILD_INCLUDE}/moeps_config/config.h @ONLY)

# ---------------------------------------------------------------- sources
# Backend files follow a naming rule so that nobody edits this list to add one:
#   *_nlopt.cc / no_nlopt.cc, *_ipopt.cc / no_ipopt.cc, *_ceres.cc / no_ceres.cc, *_mujoco.cc / no_mujoco.cc,
#   *_mpi.cc / no_mpi.cc
# are compiled only with / only without the backend.
function(moeps_filter_backends out)
  set(kept)
  foreach(f ${ARGN})
    get_filename_component(n ${f} NAME_WE)
    set(keep TRUE)
    foreach(b nlopt ipopt ceres mujoco mpi)
      string(TOUPPER ${b} B)
      if(n MATCHES "_${b}$" AND NOT n MATCHES "^no_${b}$" AND NOT MOEPS_WITH_${B})
        set(keep FALSE)
      endif()
      if(n MATCHES "^no_${b}$" AND MOEPS_WITH_${B})
        set(keep FALSE)
      endif()
    endforeach()
    if(keep)
      list(APPEND kept ${f})
    endif()
  endforeach()
  set(${out} ${kept} PARENT_SCOPE)
endfunction()

file(GLOB MOEPS_SOURCES CONFIGURE_DEPENDS
     common/*.cc solvers/*.cc models/*.cc objectives/*.cc objectives/svsl/*.cc rollouts/*.cc)
moeps_filter_backends(MOEPS_SOURCES ${MOEPS_SOURCES})
include(cmake/embed_mjcf.cmake)

add_library(moeps ${MOEPS_SOURCES})
add_library(moeps::moeps ALIAS moeps)
target_compile_features(moeps PUBLIC cxx_std_17)
target_include_directories(moeps PUBLIC
  $<BUILD_INTERFACE:${MOEPS_BUILD_INCLUDE}>
  $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>)
target_link_libraries(moeps PUBLIC Eigen3::Eigen Threads::Threads)
if(MOEPS_NATIVE_ARCH)
  target_compile_options(moeps PUBLIC -march=native)
endif()
target_compile_options(moeps PRIVATE -Wall -Wextra -Wno-unused-parameter -Wno-maybe-uninitialized)
target_link_libraries(moeps PRIVATE $<BUILD_INTERFACE:nlohmann_json::nlohmann_json>)
if(MOEPS_WITH_NLOPT)
  target_link_libraries(moeps PRIVATE NLopt::nlopt)
endif()
if(MOEPS_WITH_IPOPT)
  target_link_libraries(moeps PRIVATE PkgConfig::IPOPT)
endif()
if(MOEPS_WITH_CERES)
  target_link_libraries(moeps PRIVATE Ceres::ceres)
endif()
if(MOEPS_WITH_MUJOCO)
  target_link_libraries(moeps PRIVATE mujoco::mujoco)
endif()
if(MOEPS_WITH_MPI)
  target_link_libraries(moeps PRIVATE MPI::MPI_CXX)
endif()

# validation/: problems with known answers and the numerical checks; uses the library, never used by it.
file(GLOB MOEPS_VALIDATION_SOURCES CONFIGURE_DEPENDS validation/*.cc)
moeps_filter_backends(MOEPS_VALIDATION_SOURCES ${MOEPS_VALIDATION_SOURCES})
add_library(moeps_validation ${MOEPS_VALIDATION_SOURCES})
add_library(moeps::validation ALIAS moeps_validation)
target_link_libraries(moeps_validation PUBLIC moeps PRIVATE $<BUILD_INTERFACE:nlohmann_json::nlohmann_json>)
target_compile_options(moeps_validation PRIVATE -Wall -Wextra -Wno-unused-parameter -Wno-maybe-uninitialized)
if(MOEPS_WITH_IPOPT)
  target_link_libraries(moeps_validation PRIVATE PkgConfig::IPOPT)
endif()

# The moeps executable (apps/) and the benchmarks it runs (bench/).
file(GLOB MOEPS_APP_SOURCES CONFIGURE_DEPENDS apps/*.cc)
if(MOEPS_BUILD_BENCH)
  file(GLOB MOEPS_BENCH_SOURCES CONFIGURE_DEPENDS bench/*.cc)
  list(APPEND MOEPS_APP_SOURCES ${MOEPS_BENCH_SOURCES})
endif()
add_executable(moeps_cli ${MOEPS_APP_SOURCES})
set_target_properties(moeps_cli PROPERTIES OUTPUT_NAME moeps)
target_compile_definitions(moeps_cli PRIVATE MOEPS_BUILD_BENCH=$<BOOL:${MOEPS_BUILD_BENCH}>)
target_link_libraries(moeps_cli PRIVATE moeps moeps_validation nlohmann_json::nlohmann_json)
target_compile_options(moeps_cli PRIVATE -Wall -Wextra -Wno-unused-parameter -Wno-maybe-uninitialized)

# ---------------------------------------------------------------- tests
if(BUILD_TESTING)
  enable_testing()
  find_package(Boost 1.65 REQUIRED COMPONENTS unit_test_framework)
  file(GLOB MOEPS_TESTS CONFIGURE_DEPENDS tests/test_*.cc)
  foreach(t ${MOEPS_TESTS})
    get_filename_component(name ${t} NAME_WE)
    add_executable(${name} ${t})
    target_link_libraries(${name} PRIVATE moeps moeps_validation Boost::unit_test_framework nlohmann_json::nlohmann_json)
    target_compile_definitions(${name} PRIVATE BOOST_TEST_DYN_LINK)
    target_compile_options(${name} PRIVATE -Wall -Wextra -Wno-unused-parameter -Wno-maybe-uninitialized)
    add_test(NAME ${name} COMMAND ${name} --log_level=test_suite --report_level=short)
    set_tests_properties(${name} PROPERTIES TIMEOUT 600)
  endforeach()
  add_test(NAME install_consumer COMMAND ${CMAKE_COMMAND} -DBUILD=${PROJECT_BINARY_DIR}
           -DSOURCE=${PROJECT_SOURCE_DIR} -P ${PROJECT_SOURCE_DIR}/tests/install_consumer.cmake)
  set_tests_properties(install_consumer PROPERTIES TIMEOUT 600)
  add_test(NAME cli_smoke COMMAND ${CMAKE_COMMAND} -DMOEPS=$<TARGET_FILE:moeps_cli>
           -DWORK=${PROJECT_BINARY_DIR}/cli_smoke -P ${PROJECT_SOURCE_DIR}/tests/cli_smoke.cmake)
  if(MOEPS_BUILD_BENCH)
    add_test(NAME json_writers COMMAND ${CMAKE_COMMAND} -DMOEPS=$<TARGET_FILE:moeps_cli>
             -DWORK=${PROJECT_BINARY_DIR}/json_writers -DMUJOCO=${MOEPS_WITH_MUJOCO}
             -P ${PROJECT_SOURCE_DIR}/tests/json_writers.cmake)
    set_tests_properties(json_writers PROPERTIES TIMEOUT 300)
  endif()
  find_program(MOEPS_TIMEOUT timeout)  # coreutils
  if(MOEPS_TIMEOUT)
    add_test(NAME cli_resume COMMAND ${CMAKE_COMMAND} -DMOEPS=$<TARGET_FILE:moeps_cli> -DTIMEOUT=${MOEPS_TIMEOUT}
             -DWORK=${PROJECT_BINARY_DIR}/cli_resume -P ${PROJECT_SOURCE_DIR}/tests/cli_resume.cmake)
    set_tests_properties(cli_resume PROPERTIES TIMEOUT 300)
  endif()
  # ---- command line (helper cli): the bad-input corpus (tests/bad_input/)
  add_test(NAME cli_bad_input COMMAND ${CMAKE_COMMAND} -DMOEPS=$<TARGET_FILE:moeps_cli>
           -DDATA=${PROJECT_SOURCE_DIR}/tests/bad_input -DWORK=${PROJECT_BINARY_DIR}/cli_bad_input
           -P ${PROJECT_SOURCE_DIR}/tests/cli_bad_input.cmake)
  set_tests_properties(cli_bad_input PROPERTIES TIMEOUT 600)
  # ---- end of the command-line block
  if(MOEPS_WITH_MPI)
    # test_mpi as 2 ranks (rank 0 runs the cases, rank 1 serves), and a 2-rank `moeps train` against a single
    # process. CI runs as root: OpenMPI needs both the flag and the environment to allow it.
    set(MOEPS_MPIRUN ${MPIEXEC_EXECUTABLE} ${MPIEXEC_NUMPROC_FLAG} 2 --oversubscribe --allow-run-as-root --bind-to none)
    add_test(NAME test_mpi_2ranks COMMAND ${MOEPS_MPIRUN} $<TARGET_FILE:test_mpi> --log_level=test_suite
             --report_level=short)
    add_test(NAME train_mpi_2ranks COMMAND ${CMAKE_COMMAND} -DMOEPS=$<TARGET_FILE:moeps_cli>
             "-DMPIRUN=${MOEPS_MPIRUN}" -DWORK=${PROJECT_BINARY_DIR}/train_mpi_2ranks
             -P ${PROJECT_SOURCE_DIR}/tests/train_mpi.cmake)
    set_tests_properties(test_mpi_2ranks train_mpi_2ranks PROPERTIES TIMEOUT 300
                         ENVIRONMENT "OMPI_ALLOW_RUN_AS_ROOT=1;OMPI_ALLOW_RUN_AS_ROOT_CONFIRM=1")
  endif()
  # ---- crash safety and faults: SIGKILL + resume, a full disk (root only, else skipped)
  add_test(NAME cli_kill9 COMMAND ${CMAKE_COMMAND} -DMOEPS=$<TARGET_FILE:moeps_cli>
           -DWORK=${PROJECT_BINARY_DIR}/cli_kill9 -P ${PROJECT_SOURCE_DIR}/tests/cli_kill9.cmake)
  set_tests_properties(cli_kill9 PROPERTIES TIMEOUT 300)
  add_test(NAME cli_disk_full COMMAND sh ${PROJECT_SOURCE_DIR}/tests/cli_disk_full.sh $<TARGET_FILE:moeps_cli>
           ${PROJECT_BINARY_DIR}/cli_disk_full)
  set_tests_properties(cli_disk_full PROPERTIES TIMEOUT 300 SKIP_RETURN_CODE 77)
endif()

# ---------------------------------------------------------------- install + package config
install(TARGETS moeps moeps_validation moeps_cli EXPORT moepsTargets
        ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR}
        LIBRARY DESTINATION ${CMAKE_INSTALL_LIBDIR}
        RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
foreach(dir common solvers models objectives rollouts validation)
  install(DIRECTORY ${dir}/ DESTINATION ${CMAKE_INSTALL_INCLUDEDIR}/moeps/${dir} FILES_MATCHING PATTERN "*.h")
endforeach()
install(FILES ${MOEPS_BUILD_INCLUDE}/moeps_config/config.h DESTINATION ${CMAKE_INSTALL_INCLUDEDIR}/moeps_config)
install(EXPORT moepsTargets NAMESPACE moeps:: DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/moeps)
configure_package_config_file(cmake/moepsConfig.cmake.in ${PROJECT_BINARY_DIR}/moepsConfig.cmake
  INSTALL_DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/moeps)
write_basic_package_version_file(${PROJECT_BINARY_DIR}/moepsConfigVersion.cmake COMPATIBILITY SameMinorVersion)
install(FILES ${PROJECT_BINARY_DIR}/moepsConfig.cmake ${PROJECT_BINARY_DIR}/moepsConfigVersion.cmake
        DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/moeps)

feature_summary(WHAT ALL)
