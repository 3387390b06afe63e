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
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)  # for clang-tidy (scripts/check_format.sh)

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
find_package(OpenGL QUIET COMPONENTS EGL OpenGL)
find_package(ZLIB QUIET)

option(MOEPS_WITH_NLOPT "Build the NLopt dual-solver backend" ${NLopt_FOUND})
option(MOEPS_WITH_IPOPT "Build the Ipopt dual-solver backend" ${IPOPT_FOUND})
option(MOEPS_WITH_CERES "Build the Ceres surrogate fitter" ${Ceres_FOUND})
option(MOEPS_WITH_MUJOCO "Build the MuJoCo tasks" ${mujoco_FOUND})
option(MOEPS_WITH_MPI "Build the MPI-distributed rollouts" ${MPI_CXX_FOUND})
# The renderer needs MuJoCo, EGL, OpenGL and zlib: ON by default when all are there, forced OFF otherwise (also
# when a build directory configured before with MuJoCo is reconfigured without it).
include(CMakeDependentOption)
cmake_dependent_option(MOEPS_WITH_RENDER "Build the headless MuJoCo renderer (EGL) into the moeps executable" ON
                       "MOEPS_WITH_MUJOCO;OpenGL_EGL_FOUND;OpenGL_OpenGL_FOUND;ZLIB_FOUND" OFF)
option(BUILD_TESTING "Build the Boost.Test suite" ON)
option(BUILD_SHARED_LIBS "Build the moeps libraries as shared libraries" OFF)
option(MOEPS_NATIVE_ARCH "Compile moeps' own targets for this machine's instruction set (-march=native). \
Never passed to consumers; see cmake/moeps_flags.cmake for what it implies." OFF)
option(MOEPS_BUILD_BENCH "Build the benchmarks into the moeps executable" ON)
option(MOEPS_WERROR "Treat compiler warnings as errors in moeps' own targets" OFF)
set(MOEPS_SANITIZE "" CACHE STRING "Sanitizers for moeps' own targets: 'address;undefined', 'thread' or empty")
add_feature_info(MOEPS_WITH_NLOPT MOEPS_WITH_NLOPT "NLopt backend")
add_feature_info(MOEPS_WITH_IPOPT MOEPS_WITH_IPOPT "Ipopt backend")
add_feature_info(MOEPS_WITH_CERES MOEPS_WITH_CERES "Ceres surrogate fitter")
add_feature_info(MOEPS_WITH_MUJOCO MOEPS_WITH_MUJOCO "MuJoCo tasks")
add_feature_info(MOEPS_WITH_MPI MOEPS_WITH_MPI "MPI-distributed rollouts")
add_feature_info(MOEPS_WITH_RENDER MOEPS_WITH_RENDER "headless rendering (EGL) in the moeps executable")
add_feature_info(MOEPS_NATIVE_ARCH MOEPS_NATIVE_ARCH "-march=native")

foreach(b NLOPT IPOPT CERES MUJOCO MPI RENDER)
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
if(MOEPS_WITH_RENDER AND NOT (MOEPS_WITH_MUJOCO AND OpenGL_EGL_FOUND AND OpenGL_OpenGL_FOUND AND ZLIB_FOUND))
  message(FATAL_ERROR "MOEPS_WITH_RENDER=ON needs MuJoCo, EGL, OpenGL and zlib (apt-get install libegl-dev "
                      "libopengl-dev zlib1g-dev)")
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
#   *_mpi.cc / no_mpi.cc, *_render.cc / no_render.cc
# are compiled only with / only without the backend.
function(moeps_filter_backends out)
  set(kept)
  foreach(f ${ARGN})
    get_filename_component(n ${f} NAME_WE)
    set(keep TRUE)
    foreach(b nlopt ipopt ceres mujoco mpi render)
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

include(cmake/moeps_flags.cmake)
include(cmake/embed_mjcf.cmake)

# Shared builds: the installed moeps executable and libraries find the libraries next to them.
if(BUILD_SHARED_LIBS)
  file(RELATIVE_PATH moeps_bin_to_lib ${CMAKE_INSTALL_PREFIX}/${CMAKE_INSTALL_BINDIR}
       ${CMAKE_INSTALL_PREFIX}/${CMAKE_INSTALL_LIBDIR})
  set(CMAKE_INSTALL_RPATH "$ORIGIN" "$ORIGIN/${moeps_bin_to_lib}")
  set(CMAKE_INSTALL_RPATH_USE_LINK_PATH ON)
endif()

# The libraries, one per component (target moeps_<c>, exported and aliased as moeps::<c>, file libmoeps_<c>):
#   core        common/ solvers/ models/ objectives/*.cc   PUBLIC Eigen only; NLopt, Ipopt, Ceres private
#   svsl        objectives/svsl/                           core
#   diskill     objectives/diskill/ (Di-SkilL's updates)   core
#   rollouts    rollouts/                                  core; MuJoCo, MPI private
#   validation  validation/ (known answers, primal solves) core, svsl, rollouts; Ipopt private
# and moeps::moeps, an INTERFACE target linking all five (what `moeps::moeps` always meant).
function(moeps_add_component c)
  cmake_parse_arguments(ARG "" "" "SOURCES;PUBLIC;PRIVATE" ${ARGN})
  moeps_filter_backends(srcs ${ARG_SOURCES})
  add_library(moeps_${c} ${srcs})
  add_library(moeps::${c} ALIAS moeps_${c})
  set_target_properties(moeps_${c} PROPERTIES EXPORT_NAME ${c} VERSION ${PROJECT_VERSION}
                        SOVERSION ${PROJECT_VERSION_MAJOR}.${PROJECT_VERSION_MINOR})
  target_compile_features(moeps_${c} PUBLIC cxx_std_17)
  target_link_libraries(moeps_${c} PUBLIC ${ARG_PUBLIC} PRIVATE ${ARG_PRIVATE})
  moeps_use_build_flags(moeps_${c})
  # nlohmann-json is header-only and used inside .cc files only: its include path, without a link dependency
  # that an export set would have to carry.
  target_include_directories(moeps_${c} PRIVATE
                             $<TARGET_PROPERTY:nlohmann_json::nlohmann_json,INTERFACE_INCLUDE_DIRECTORIES>)
endfunction()

file(GLOB MOEPS_CORE_SOURCES CONFIGURE_DEPENDS common/*.cc solvers/*.cc models/*.cc objectives/*.cc)
set(core_private Threads::Threads)
if(MOEPS_WITH_NLOPT)
  list(APPEND core_private NLopt::nlopt)
endif()
if(MOEPS_WITH_IPOPT)
  list(APPEND core_private PkgConfig::IPOPT)
endif()
if(MOEPS_WITH_CERES)
  list(APPEND core_private Ceres::ceres)
endif()
moeps_add_component(core SOURCES ${MOEPS_CORE_SOURCES} PUBLIC Eigen3::Eigen PRIVATE ${core_private})
# The kernels must not fuse multiplies and adds: their baseline and AVX2 copies give the same doubles only so
# (models/kernels.h). -fno-trapping-math (no FP exception is ever enabled) lets GCC turn the exp's range
# clamps into vector selects; it changes no result.
set_source_files_properties(models/kernels.cc PROPERTIES COMPILE_OPTIONS "-ffp-contract=off;-fno-trapping-math")
# The network's forward pass gives each sample the same doubles alone or in a batch only without fused
# multiply-adds (models/mlp.h), whatever instruction set the build targets.
set_source_files_properties(models/mlp.cc PROPERTIES COMPILE_OPTIONS "-ffp-contract=off")
target_include_directories(moeps_core PUBLIC
  $<BUILD_INTERFACE:${MOEPS_BUILD_INCLUDE}>
  $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>)
target_compile_definitions(moeps_core PUBLIC ${MOEPS_ABI_DEFINITIONS})

file(GLOB MOEPS_SVSL_SOURCES CONFIGURE_DEPENDS objectives/svsl/*.cc)
moeps_add_component(svsl SOURCES ${MOEPS_SVSL_SOURCES} PUBLIC moeps_core PRIVATE Threads::Threads)

file(GLOB MOEPS_DISKILL_SOURCES CONFIGURE_DEPENDS objectives/diskill/*.cc)
moeps_add_component(diskill SOURCES ${MOEPS_DISKILL_SOURCES} PUBLIC moeps_core)

file(GLOB MOEPS_ROLLOUTS_SOURCES CONFIGURE_DEPENDS rollouts/*.cc)
set(rollouts_private Threads::Threads)
if(MOEPS_WITH_MUJOCO)
  list(APPEND rollouts_private mujoco::mujoco)
endif()
if(MOEPS_WITH_MPI)
  list(APPEND rollouts_private MPI::MPI_CXX)
endif()
moeps_add_component(rollouts SOURCES ${MOEPS_ROLLOUTS_SOURCES} PUBLIC moeps_core PRIVATE ${rollouts_private})

# validation/: problems with known answers and the numerical checks; uses the library, never used by it.
file(GLOB MOEPS_VALIDATION_SOURCES CONFIGURE_DEPENDS validation/*.cc)
set(validation_private)
if(MOEPS_WITH_IPOPT)
  list(APPEND validation_private PkgConfig::IPOPT)
endif()
moeps_add_component(validation SOURCES ${MOEPS_VALIDATION_SOURCES} PUBLIC moeps_core moeps_svsl moeps_rollouts
                    PRIVATE ${validation_private})

add_library(moeps INTERFACE)
add_library(moeps::moeps ALIAS moeps)
target_link_libraries(moeps INTERFACE moeps_core moeps_svsl moeps_diskill moeps_rollouts moeps_validation)

# render/: the headless renderer and image files, used by the moeps executable and the tests; not installed.
file(GLOB MOEPS_RENDER_SOURCES CONFIGURE_DEPENDS render/*.cc)
moeps_filter_backends(moeps_render_sources ${MOEPS_RENDER_SOURCES})
add_library(moeps_render STATIC ${moeps_render_sources})
target_link_libraries(moeps_render PUBLIC moeps_rollouts)
if(MOEPS_WITH_RENDER)
  target_link_libraries(moeps_render PRIVATE mujoco::mujoco OpenGL::EGL OpenGL::OpenGL ZLIB::ZLIB)
endif()
moeps_use_build_flags(moeps_render)

# The moeps executable (apps/) and the benchmarks it runs (bench/).
file(GLOB MOEPS_APP_SOURCES CONFIGURE_DEPENDS apps/*.cc)
if(MOEPS_BUILD_BENCH)
  file(GLOB MOEPS_BENCH_SOURCES CONFIGURE_DEPENDS bench/*.cc)
  list(APPEND MOEPS_APP_SOURCES ${MOEPS_BENCH_SOURCES})
endif()
add_executable(moeps_cli ${MOEPS_APP_SOURCES})
set_target_properties(moeps_cli PROPERTIES OUTPUT_NAME moeps)
target_compile_definitions(moeps_cli PRIVATE MOEPS_BUILD_BENCH=$<BOOL:${MOEPS_BUILD_BENCH}>)
# MPI first: the sequential MUMPS behind Ipopt exports stub MPI functions (rank 0 everywhere), and the dynamic
# linker binds each symbol to the first library that has it (mpi::Init checks this at run time).
set(moeps_mpi_first $<$<BOOL:${MOEPS_WITH_MPI}>:MPI::MPI_CXX>)
target_link_libraries(moeps_cli PRIVATE ${moeps_mpi_first} moeps moeps_render Threads::Threads
                      nlohmann_json::nlohmann_json)
moeps_use_build_flags(moeps_cli)

# The optional LibTorch comparison of the network step (bench/torch/): its own program, so that neither the
# library nor the moeps executable ever links LibTorch. -DMOEPS_BENCH_TORCH=ON needs Debian's libtorch-dev.
option(MOEPS_BENCH_TORCH "build moeps_bench_torch (the network step against LibTorch)" OFF)
if(MOEPS_BENCH_TORCH)
  find_package(Torch REQUIRED)
  add_executable(moeps_bench_torch bench/torch/nets_torch.cc)
  target_link_libraries(moeps_bench_torch PRIVATE moeps_core ${TORCH_LIBRARIES})
  moeps_use_build_flags(moeps_bench_torch)
endif()

# ---------------------------------------------------------------- tests
if(BUILD_TESTING)
  enable_testing()
  find_package(Boost 1.65 REQUIRED COMPONENTS unit_test_framework)
  file(GLOB MOEPS_TESTS CONFIGURE_DEPENDS tests/test_*.cc)
  foreach(t ${MOEPS_TESTS})
    get_filename_component(name ${t} NAME_WE)
    add_executable(${name} ${t})
    target_link_libraries(${name} PRIVATE ${moeps_mpi_first} moeps moeps_render Boost::unit_test_framework
                          Threads::Threads nlohmann_json::nlohmann_json)
    target_compile_definitions(${name} PRIVATE BOOST_TEST_DYN_LINK)
    moeps_use_build_flags(${name})
    add_test(NAME ${name} COMMAND ${name} --log_level=test_suite --report_level=short)
    set_tests_properties(${name} PROPERTIES TIMEOUT 600)
  endforeach()
  # Install into a scratch prefix, then build against it, each as a separate CMake project: tests/consumer
  # (moeps::core only, with MuJoCo/MPI/Ceres/NLopt/Ipopt invisible to it), examples/ (every example, run), and
  # every installed header compiled on its own. A sanitized build passes its sanitizer flags to the consumers
  # (a sanitized static library needs the sanitizer runtime in the program); otherwise they get no flags.
  string(REPLACE ";" " " moeps_consumer_flags "${MOEPS_SANITIZE_FLAGS}")
  add_test(NAME install_consumer COMMAND ${CMAKE_COMMAND} -DBUILD=${PROJECT_BINARY_DIR}
           -DSOURCE=${PROJECT_SOURCE_DIR} "-DFLAGS=${moeps_consumer_flags}" -DCXX=${CMAKE_CXX_COMPILER}
           -DSHARED=${BUILD_SHARED_LIBS}
           -P ${PROJECT_SOURCE_DIR}/tests/install_consumer.cmake)
  set_tests_properties(install_consumer PROPERTIES TIMEOUT 900 RUN_SERIAL TRUE)
  add_test(NAME cli_smoke COMMAND ${CMAKE_COMMAND} -DMOEPS=$<TARGET_FILE:moeps_cli>
           -DWORK=${PROJECT_BINARY_DIR}/cli_smoke -DBENCH=${MOEPS_BUILD_BENCH}
           -P ${PROJECT_SOURCE_DIR}/tests/cli_smoke.cmake)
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
  add_test(NAME cli_diskill COMMAND ${CMAKE_COMMAND} -DMOEPS=$<TARGET_FILE:moeps_cli> -DTIMEOUT=${MOEPS_TIMEOUT}
           -DWORK=${PROJECT_BINARY_DIR}/cli_diskill -P ${PROJECT_SOURCE_DIR}/tests/cli_diskill.cmake)
  set_tests_properties(cli_diskill PROPERTIES TIMEOUT 600)
  add_test(NAME cli_hireps COMMAND ${CMAKE_COMMAND} -DMOEPS=$<TARGET_FILE:moeps_cli> -DTIMEOUT=${MOEPS_TIMEOUT}
           -DWORK=${PROJECT_BINARY_DIR}/cli_hireps -P ${PROJECT_SOURCE_DIR}/tests/cli_hireps.cmake)
  set_tests_properties(cli_hireps PROPERTIES TIMEOUT 600)
  add_test(NAME cli_ladips COMMAND ${CMAKE_COMMAND} -DMOEPS=$<TARGET_FILE:moeps_cli> -DTIMEOUT=${MOEPS_TIMEOUT}
           -DWORK=${PROJECT_BINARY_DIR}/cli_ladips -P ${PROJECT_SOURCE_DIR}/tests/cli_ladips.cmake)
  set_tests_properties(cli_ladips PROPERTIES TIMEOUT 600)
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
    set(moeps_mpi_env "OMPI_ALLOW_RUN_AS_ROOT=1;OMPI_ALLOW_RUN_AS_ROOT_CONFIRM=1")
    if("address" IN_LIST MOEPS_SANITIZE)
      # OpenMPI's components are dlopen'ed and unloaded again at MPI_Finalize, leaving allocations that
      # LeakSanitizer reports as "<unknown module>", which no suppression by library name can match. Leak checking
      # stays on for every other test (and for the single-process test_mpi); addressing errors are still caught.
      list(APPEND moeps_mpi_env "ASAN_OPTIONS=detect_leaks=0:strict_string_checks=1")
    endif()
    set_tests_properties(test_mpi_2ranks train_mpi_2ranks PROPERTIES TIMEOUT 300 ENVIRONMENT "${moeps_mpi_env}")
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
include(cmake/moeps_install.cmake)

# Doxygen API documentation from the installed (public) headers: cmake --build build --target docs
find_package(Doxygen QUIET)
if(DOXYGEN_FOUND)
  include(cmake/docs.cmake)
endif()


feature_summary(WHAT ALL)

# ---------------------------------------------------------------- consumer-speed measurement
# A stand-alone program that links only the library and sets no process-wide malloc options: it times the
# contextual-MORE step exactly as a plain user of the library gets it (bench/RESULTS.md compares it with
# `moeps bench step`). Not installed.
if(MOEPS_BUILD_BENCH)
  add_executable(moeps_consumer_step bench/consumer/consumer_step.cc)
  target_link_libraries(moeps_consumer_step PRIVATE moeps)
  if(MOEPS_SANITIZE)
    moeps_use_build_flags(moeps_consumer_step)  # a sanitized static library needs the runtime in the program
  endif()
  if(BUILD_TESTING AND NOT MOEPS_SANITIZE)
    # Fails if a contextual-MORE step allocates a block >= 64 KiB (what made a plain program 2-10x slower). Not
    # in a sanitized build: the program counts allocations by replacing malloc, which the sanitizers own there.
    add_test(NAME consumer_step_allocations COMMAND moeps_consumer_step --repeats 5 --check)
  endif()
endif()

option(MOEPS_FUZZ "Build the libFuzzer targets in fuzz/ (clang; see scripts/ci_fuzz.sh)" OFF)
if(MOEPS_FUZZ)
  add_subdirectory(fuzz)
endif()
