# Build flags of moeps' own targets (libraries, the moeps executable, the tests), as two INTERFACE targets that
# are linked only through $<BUILD_INTERFACE:...>, so nothing here reaches a consumer of the installed or exported
# package except the one definition EIGEN_MAX_ALIGN_BYTES described below.
#
#   moeps_warnings     -Wall -Wextra (+ -Werror with MOEPS_WERROR=ON)
#   moeps_build_flags  -march=native (MOEPS_NATIVE_ARCH=ON) and the sanitizers (MOEPS_SANITIZE)
#
# MOEPS_NATIVE_ARCH and Eigen's ABI. Eigen chooses how it allocates and frees the storage of dynamic-size
# matrices from the instruction set a file is compiled for: with AVX / AVX-512 its default alignment is 32 / 64
# bytes, which glibc's malloc does not give, so Eigen over-allocates and keeps the offset in front of the block
# ("handmade" aligned malloc); with SSE2 only it is 16 bytes and Eigen calls malloc / free directly. A VectorXd
# allocated inside a -march=native moeps and destroyed by inline Eigen code in a consumer compiled without it
# is freed through the wrong path ("double free or corruption"). Eigen computes its default alignment as
# max(alignment of the instruction set, EIGEN_MAX_ALIGN_BYTES), so defining EIGEN_MAX_ALIGN_BYTES=64 (the
# largest any x86 instruction set asks for) for moeps AND every consumer makes the allocation path the same in
# both, whatever either is compiled for. That is why a native build puts this one definition on the PUBLIC
# interface of moeps::core (and into moeps.pc's Cflags).
#
# What this relies on: no public header has a fixed-size Eigen member, argument or return value whose size is
# a multiple of 32 bytes (Vector4d, Matrix2d, Matrix4d, Vector8f, Quaterniond, Affine3d, ...): Eigen aligns
# those to min(their size, the instruction set's vector width), 32 or 64 bytes in a native moeps but 16 in an
# SSE2 consumer, so a struct holding one would have two layouts. 16-byte ones (Vector2d) and non-vectorisable
# ones (Vector3d) are aligned the same everywhere. ctest install_consumer compiles every installed header on its
# own and fails if one of them names such a type.
# Inline Eigen code compiled twice (in moeps with -march=native, in the consumer without) is one function for
# the linker, which may keep either copy: both are correct on the build machine, which is the only machine a
# native build is for.
add_library(moeps_warnings INTERFACE)
target_compile_options(moeps_warnings INTERFACE -Wall -Wextra -Wno-unused-parameter
                       $<$<CXX_COMPILER_ID:GNU>:-Wno-maybe-uninitialized>)
if(MOEPS_WERROR)
  target_compile_options(moeps_warnings INTERFACE -Werror)
endif()

add_library(moeps_build_flags INTERFACE)
if(MOEPS_NATIVE_ARCH)
  target_compile_options(moeps_build_flags INTERFACE -march=native)
endif()
set(MOEPS_ABI_DEFINITIONS)
if(MOEPS_NATIVE_ARCH)
  set(MOEPS_ABI_DEFINITIONS EIGEN_MAX_ALIGN_BYTES=64)
endif()

if(MOEPS_SANITIZE)
  set(moeps_known_sanitizers address undefined thread)
  foreach(s ${MOEPS_SANITIZE})
    if(NOT s IN_LIST moeps_known_sanitizers)
      message(FATAL_ERROR "MOEPS_SANITIZE = ${MOEPS_SANITIZE}: '${s}' is not one of address, undefined, thread")
    endif()
  endforeach()
  if("thread" IN_LIST MOEPS_SANITIZE AND ("address" IN_LIST MOEPS_SANITIZE OR "undefined" IN_LIST MOEPS_SANITIZE))
    message(FATAL_ERROR "MOEPS_SANITIZE = ${MOEPS_SANITIZE}: thread cannot be combined with address/undefined")
  endif()
  string(REPLACE ";" "," moeps_sanitize_list "${MOEPS_SANITIZE}")
  set(MOEPS_SANITIZE_FLAGS -fsanitize=${moeps_sanitize_list} -fno-omit-frame-pointer)
  if("undefined" IN_LIST MOEPS_SANITIZE)
    # Report and stop at the first finding (UBSAN_OPTIONS=halt_on_error=1 then makes it an error exit).
    list(APPEND MOEPS_SANITIZE_FLAGS -fno-sanitize-recover=undefined)
  endif()
  target_compile_options(moeps_build_flags INTERFACE ${MOEPS_SANITIZE_FLAGS})
  target_link_options(moeps_build_flags INTERFACE ${MOEPS_SANITIZE_FLAGS})
endif()

# Every moeps target (library, executable, test) gets both, PRIVATE. They are applied as the targets' usage
# requirements rather than linked, so that no export set needs them: a static library's private links are
# recorded in its exported interface.
function(moeps_use_build_flags target)
  foreach(t moeps_warnings moeps_build_flags)
    target_compile_options(${target} PRIVATE $<TARGET_PROPERTY:${t},INTERFACE_COMPILE_OPTIONS>)
    target_link_options(${target} PRIVATE $<TARGET_PROPERTY:${t},INTERFACE_LINK_OPTIONS>)
  endforeach()
endfunction()
