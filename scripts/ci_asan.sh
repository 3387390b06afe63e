#!/usr/bin/env bash
# CI b: clang, Debug (assertions on; -O1 so that the suite runs in minutes), AddressSanitizer +
# UndefinedBehaviorSanitizer, -Werror; the whole suite. Leak checking is on; OpenMPI's own allocations that it
# never frees are suppressed (.ci/lsan.supp), nothing of ours.
set -euo pipefail
cd "$(dirname "$0")/.."
. scripts/ci_lib.sh
export ASAN_OPTIONS=detect_leaks=1:abort_on_error=0:strict_string_checks=1
export UBSAN_OPTIONS=halt_on_error=1:print_stacktrace=1
export LSAN_OPTIONS=suppressions=$PWD/.ci/lsan.supp:print_suppressions=0
ci_configure build-asan -DCMAKE_CXX_COMPILER=clang++-14 -DCMAKE_BUILD_TYPE=Debug -DCMAKE_CXX_FLAGS_DEBUG="-g -O1" \
  -DMOEPS_SANITIZE="address;undefined" -DMOEPS_WERROR=ON
ci_build build-asan
ci_ctest build-asan
