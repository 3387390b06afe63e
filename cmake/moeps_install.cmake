# Install rules, the package configs (install tree and build tree) and the pkg-config files.

# ---------------------------------------------------------------- public headers
# Every header of the library folders is public except these: they are implementation details of one folder
# (the density and exp kernels behind models/mixture.h, the backend adapters behind solvers/solver.h's MakeSolver, the Ipopt helpers that include Ipopt's headers,
# the shared convergence measure, the primal solves used by the checks). apps/ and bench/ headers are never
# installed. No public header may include one of these (ctest install_consumer compiles every installed header
# on its own against the install).
set(MOEPS_INTERNAL_HEADERS
    models/kernels.h
    solvers/exact_newton.h
    solvers/ipopt_backend.h
    solvers/ipopt_util.h
    solvers/nlopt_backend.h
    solvers/projected_gradient.h
    validation/primal.h)
file(GLOB MOEPS_PUBLIC_HEADERS RELATIVE ${PROJECT_SOURCE_DIR} CONFIGURE_DEPENDS
     common/*.h solvers/*.h models/*.h objectives/*.h objectives/svsl/*.h objectives/diskill/*.h rollouts/*.h
     validation/*.h)
list(REMOVE_ITEM MOEPS_PUBLIC_HEADERS ${MOEPS_INTERNAL_HEADERS})
foreach(h ${MOEPS_PUBLIC_HEADERS})
  get_filename_component(dir ${h} DIRECTORY)
  install(FILES ${h} DESTINATION ${CMAKE_INSTALL_INCLUDEDIR}/moeps/${dir} COMPONENT dev)
endforeach()
install(FILES ${MOEPS_BUILD_INCLUDE}/moeps_config/config.h DESTINATION ${CMAKE_INSTALL_INCLUDEDIR}/moeps_config
        COMPONENT dev)

# ---------------------------------------------------------------- targets
set(MOEPS_COMPONENTS core svsl diskill rollouts validation)
foreach(c ${MOEPS_COMPONENTS})
  install(TARGETS moeps_${c} EXPORT moeps-${c}-targets
          ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR}
          LIBRARY DESTINATION ${CMAKE_INSTALL_LIBDIR}
          RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
  install(EXPORT moeps-${c}-targets NAMESPACE moeps:: DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/moeps)
  export(EXPORT moeps-${c}-targets NAMESPACE moeps:: FILE ${PROJECT_BINARY_DIR}/moeps-${c}-targets.cmake)
endforeach()
install(TARGETS moeps EXPORT moeps-all-targets)
install(EXPORT moeps-all-targets NAMESPACE moeps:: DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/moeps)
export(EXPORT moeps-all-targets NAMESPACE moeps:: FILE ${PROJECT_BINARY_DIR}/moeps-all-targets.cmake)
install(TARGETS moeps_cli RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})

# ---------------------------------------------------------------- package config
# What a component's users must find: with static libraries, the private backends of the component itself
# (their link lines are in the exported targets); with shared libraries nothing but Eigen.
if(BUILD_SHARED_LIBS)
  set(MOEPS_STATIC 0)
else()
  set(MOEPS_STATIC 1)
endif()
set(MOEPS_DEPS_core Threads)
set(MOEPS_DEPS_svsl Threads)
set(MOEPS_DEPS_diskill)
set(MOEPS_DEPS_rollouts Threads)
set(MOEPS_DEPS_validation)
foreach(b NLOPT IPOPT CERES)
  if(MOEPS_WITH_${b})
    list(APPEND MOEPS_DEPS_core ${b})
  endif()
endforeach()
foreach(b MUJOCO MPI)
  if(MOEPS_WITH_${b})
    list(APPEND MOEPS_DEPS_rollouts ${b})
  endif()
endforeach()
if(MOEPS_WITH_IPOPT)
  list(APPEND MOEPS_DEPS_validation IPOPT)
endif()

configure_package_config_file(cmake/moepsConfig.cmake.in ${PROJECT_BINARY_DIR}/install-config/moepsConfig.cmake
  INSTALL_DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/moeps)
# The build tree is a package too: find_package(moeps) with moeps_DIR (or CMAKE_PREFIX_PATH) = the build dir.
configure_package_config_file(cmake/moepsConfig.cmake.in ${PROJECT_BINARY_DIR}/moepsConfig.cmake
  INSTALL_DESTINATION ${PROJECT_BINARY_DIR} INSTALL_PREFIX ${PROJECT_BINARY_DIR})
write_basic_package_version_file(${PROJECT_BINARY_DIR}/moepsConfigVersion.cmake COMPATIBILITY SameMinorVersion)
install(FILES ${PROJECT_BINARY_DIR}/install-config/moepsConfig.cmake ${PROJECT_BINARY_DIR}/moepsConfigVersion.cmake
        DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/moeps)

# ---------------------------------------------------------------- pkg-config
# moeps-<component>.pc for each component and moeps.pc for all of them, e.g.
#   c++ -std=c++17 main.cc $(pkg-config --cflags --libs moeps-core)
# (add --static for a static moeps: the backends' libraries then come from Libs.private / Requires.private).
# Relocatable: the prefix is found from the .pc file's own place (cmake --install --prefix P works).
file(RELATIVE_PATH MOEPS_PC_TO_PREFIX ${CMAKE_INSTALL_PREFIX}/${CMAKE_INSTALL_LIBDIR}/pkgconfig ${CMAKE_INSTALL_PREFIX})
string(REGEX REPLACE "/$" "" MOEPS_PC_TO_PREFIX "${MOEPS_PC_TO_PREFIX}")
set(MOEPS_PC_CFLAGS "")
foreach(d ${MOEPS_ABI_DEFINITIONS})
  string(APPEND MOEPS_PC_CFLAGS " -D${d}")
endforeach()
set(MOEPS_PC_REQUIRES_core "eigen3")
set(MOEPS_PC_REQUIRES_svsl "moeps-core = ${PROJECT_VERSION}")
set(MOEPS_PC_REQUIRES_diskill "moeps-core = ${PROJECT_VERSION}")
set(MOEPS_PC_REQUIRES_rollouts "moeps-core = ${PROJECT_VERSION}")
set(MOEPS_PC_REQUIRES_validation
    "moeps-core = ${PROJECT_VERSION}, moeps-svsl = ${PROJECT_VERSION}, moeps-rollouts = ${PROJECT_VERSION}")
set(MOEPS_PC_PRIVATE_core "")
set(MOEPS_PC_LIBSPRIVATE_core "-pthread")
if(MOEPS_WITH_NLOPT)
  string(APPEND MOEPS_PC_PRIVATE_core " nlopt")
endif()
if(MOEPS_WITH_IPOPT)
  string(APPEND MOEPS_PC_PRIVATE_core " ipopt")
endif()
if(MOEPS_WITH_CERES)
  string(APPEND MOEPS_PC_LIBSPRIVATE_core " -lceres -lglog")
endif()
set(MOEPS_PC_PRIVATE_svsl "")
set(MOEPS_PC_LIBSPRIVATE_svsl "-pthread")
set(MOEPS_PC_PRIVATE_diskill "")
set(MOEPS_PC_LIBSPRIVATE_diskill "")
set(MOEPS_PC_PRIVATE_rollouts "")
set(MOEPS_PC_LIBSPRIVATE_rollouts "-pthread")
if(MOEPS_WITH_MUJOCO)
  string(APPEND MOEPS_PC_LIBSPRIVATE_rollouts " -lmujoco")
endif()
if(MOEPS_WITH_MPI)
  string(APPEND MOEPS_PC_PRIVATE_rollouts " ompi-cxx")
endif()
set(MOEPS_PC_PRIVATE_validation "")
set(MOEPS_PC_LIBSPRIVATE_validation "")
if(MOEPS_WITH_IPOPT)
  set(MOEPS_PC_PRIVATE_validation "ipopt")
endif()
foreach(c ${MOEPS_COMPONENTS})
  set(PC_NAME "moeps-${c}")
  set(PC_DESCRIPTION "moeps ${c}")
  set(PC_REQUIRES "${MOEPS_PC_REQUIRES_${c}}")
  set(PC_REQUIRES_PRIVATE "${MOEPS_PC_PRIVATE_${c}}")
  set(PC_LIBS "-lmoeps_${c}")
  set(PC_LIBS_PRIVATE "${MOEPS_PC_LIBSPRIVATE_${c}}")
  set(PC_CFLAGS "${MOEPS_PC_CFLAGS}")
  if(NOT c STREQUAL "core")
    set(PC_CFLAGS "")
  endif()
  configure_file(cmake/moeps.pc.in ${PROJECT_BINARY_DIR}/pkgconfig/moeps-${c}.pc @ONLY)
endforeach()
set(PC_NAME "moeps")
set(PC_DESCRIPTION "moeps: every component (core, svsl, diskill, rollouts, validation)")
set(PC_REQUIRES "moeps-validation = ${PROJECT_VERSION}, moeps-diskill = ${PROJECT_VERSION}")
set(PC_REQUIRES_PRIVATE "")
set(PC_LIBS "")
set(PC_LIBS_PRIVATE "")
set(PC_CFLAGS "")
configure_file(cmake/moeps.pc.in ${PROJECT_BINARY_DIR}/pkgconfig/moeps.pc @ONLY)
install(DIRECTORY ${PROJECT_BINARY_DIR}/pkgconfig/ DESTINATION ${CMAKE_INSTALL_LIBDIR}/pkgconfig
        FILES_MATCHING PATTERN "*.pc")
