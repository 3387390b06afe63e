# The moeps examples: a separate CMake project built against an installed (or build-tree) moeps.
#   cmake -S examples -B build-examples -DCMAKE_PREFIX_PATH=<moeps prefix or build dir> && cmake --build build-examples
# Each program prints what it did and returns non-zero if the result is not what it should be.
cmake_minimum_required(VERSION 3.16)
project(moeps_examples LANGUAGES CXX)

find_package(moeps 0.1 REQUIRED COMPONENTS core svsl diskill)

add_executable(more_step more_step.cc)
target_link_libraries(more_step PRIVATE moeps::core)
add_executable(reps_step reps_step.cc)
target_link_libraries(reps_step PRIVATE moeps::core)
add_executable(custom_dual custom_dual.cc)
target_link_libraries(custom_dual PRIVATE moeps::core)
add_executable(ask_tell ask_tell.cc)
target_link_libraries(ask_tell PRIVATE moeps::core)
add_executable(kl_projection kl_projection.cc)
target_link_libraries(kl_projection PRIVATE moeps::core)
add_executable(svsl_custom_task svsl_custom_task.cc)
target_link_libraries(svsl_custom_task PRIVATE moeps::svsl)
add_executable(diskill_custom_task diskill_custom_task.cc)
target_link_libraries(diskill_custom_task PRIVATE moeps::diskill)
add_executable(baselines_custom_task baselines_custom_task.cc)
target_link_libraries(baselines_custom_task PRIVATE moeps::core)

enable_testing()
foreach(e more_step reps_step custom_dual ask_tell kl_projection svsl_custom_task diskill_custom_task
        baselines_custom_task)
  add_test(NAME ${e} COMMAND ${e})
endforeach()
