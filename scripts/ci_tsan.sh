#!/usr/bin/env bash
# CI c: clang + ThreadSanitizer on what starts threads: the rollout engine's pool (test_rollout_engine), the
# trainer's parallel fine-tuning (test_svsl: threads_do_not_change_the_result and the threaded cases), LaDiPS's
# parallel option updates (test_ladips), and any test_*thread*.cc. Only those targets are built.
set -euo pipefail
cd "$(dirname "$0")/.."
. scripts/ci_lib.sh
export TSAN_OPTIONS=halt_on_error=1:second_deadlock_stack=1
tests=(test_rollout_engine test_svsl test_faults test_diskill test_ladips)
for f in tests/test_*thread*.cc; do [ -e "$f" ] && tests+=("$(basename "$f" .cc)"); done
ci_configure build-tsan -DCMAKE_CXX_COMPILER=clang++-14 -DCMAKE_BUILD_TYPE=RelWithDebInfo -DMOEPS_SANITIZE=thread \
  -DMOEPS_WITH_MPI=OFF -DMOEPS_BUILD_BENCH=OFF
ci_build build-tsan "${tests[@]}"
regex="^($(IFS='|'; echo "${tests[*]}"))\$"
ci_ctest build-tsan -R "$regex"
