# A C++ user's project: find_package(moeps) from an installed moeps, then one MORE step.
cmake_minimum_required(VERSION 3.16)
project(moeps_consumer LANGUAGES CXX)
find_package(moeps REQUIRED)
add_executable(consumer main.cc)
target_link_libraries(consumer PRIVATE moeps::moeps)
