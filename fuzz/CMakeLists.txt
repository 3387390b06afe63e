# libFuzzer targets (MOEPS_FUZZ=ON; clang only). scripts/ci_fuzz.sh configures the build that runs them:
# the whole tree is compiled with -fsanitize=fuzzer-no-link,address,undefined there (CMAKE_CXX_FLAGS), so the
# library's code is instrumented for coverage and checked by the sanitizers; each target here adds libFuzzer's
# main (-fsanitize=fuzzer). Targets:
#   fuzz_config      SvslConfig::ApplyText          (objectives/svsl/config.h)
#   fuzz_model       Mixture::Parse                 (models/mixture.h)
#   fuzz_checkpoint  SvslTrainer::LoadCheckpoint    (objectives/svsl/trainer.h)
#   fuzz_numbers     ParseDouble / ParseInteger     (common/numbers.h, if present)
#   fuzz_cli         moeps::app::ParseOnly          (apps/app.h, if present; the apps sources without main.cc)
# Seed inputs: fuzz/corpus/<target>/; every crash or hang found: fuzz/regressions/<target>/ (both replayed by
# scripts/ci_fuzz.sh). Dictionaries: fuzz/<target>.dict.
if(NOT CMAKE_CXX_COMPILER_ID MATCHES "Clang")
  message(FATAL_ERROR "MOEPS_FUZZ=ON needs clang (libFuzzer): configure with -DCMAKE_CXX_COMPILER=clang++")
endif()
if(NOT CMAKE_CXX_FLAGS MATCHES "fuzzer-no-link")
  message(WARNING "MOEPS_FUZZ: the library is not compiled with -fsanitize=fuzzer-no-link (CMAKE_CXX_FLAGS); "
                  "the targets build but fuzz without the library's coverage. Use scripts/ci_fuzz.sh.")
endif()

set(MOEPS_FUZZ_FLAGS -fsanitize=fuzzer,address,undefined -fno-sanitize-recover=undefined)
set(MOEPS_FUZZ_TARGETS)

function(moeps_fuzz_target name)
  add_executable(${name} ${ARGN})
  target_include_directories(${name} PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
  target_compile_options(${name} PRIVATE ${MOEPS_FUZZ_FLAGS})
  target_link_options(${name} PRIVATE ${MOEPS_FUZZ_FLAGS})
  target_link_libraries(${name} PRIVATE moeps)
  set(MOEPS_FUZZ_TARGETS ${MOEPS_FUZZ_TARGETS} ${name} PARENT_SCOPE)
endfunction()

moeps_fuzz_target(fuzz_config fuzz_config.cc)
moeps_fuzz_target(fuzz_model fuzz_model.cc)
moeps_fuzz_target(fuzz_checkpoint fuzz_checkpoint.cc)
if(EXISTS ${PROJECT_SOURCE_DIR}/common/numbers.h)
  moeps_fuzz_target(fuzz_numbers fuzz_numbers.cc)
endif()
if(EXISTS ${PROJECT_SOURCE_DIR}/apps/app.h)
  file(GLOB MOEPS_FUZZ_APP_SOURCES CONFIGURE_DEPENDS ${PROJECT_SOURCE_DIR}/apps/*.cc)
  list(FILTER MOEPS_FUZZ_APP_SOURCES EXCLUDE REGEX "/apps/main\\.cc$")
  moeps_fuzz_target(fuzz_cli fuzz_cli.cc ${MOEPS_FUZZ_APP_SOURCES})
  # Whatever the moeps executable links (the validation library, CLI11, nlohmann-json, ...), the benchmarks
  # excepted: they are not part of parsing, and the apps know the switch.
  if(TARGET moeps_cli)
    get_target_property(moeps_fuzz_cli_libs moeps_cli LINK_LIBRARIES)
    if(moeps_fuzz_cli_libs)
      target_link_libraries(fuzz_cli PRIVATE ${moeps_fuzz_cli_libs})
    endif()
    get_target_property(moeps_fuzz_cli_includes moeps_cli INCLUDE_DIRECTORIES)
    if(moeps_fuzz_cli_includes)
      target_include_directories(fuzz_cli PRIVATE ${moeps_fuzz_cli_includes})
    endif()
  else()
    target_link_libraries(fuzz_cli PRIVATE moeps_validation)
  endif()
  target_compile_definitions(fuzz_cli PRIVATE MOEPS_BUILD_BENCH=0)
endif()

# One target that builds them all: cmake --build build-fuzz --target moeps_fuzz_all
add_custom_target(moeps_fuzz_all DEPENDS ${MOEPS_FUZZ_TARGETS})
