#!/usr/bin/env bash
# Set up, build and run every CI configuration (this is what CI runs, through .ci/run):
#   release   build/          Release, gcc, all installed backends, whole suite + examples against the install
#   asan      build-asan/     clang Debug, ASan + UBSan, -Werror, whole suite
#   tsan      build-tsan/     clang, TSan, the threaded tests only
#   minimal   build-minimal/  every optional backend OFF, shared libraries, its suite
#   fuzz                      scripts/ci_fuzz.sh (libFuzzer targets, bounded time), when present
#   format                    scripts/check_format.sh: clang-format on every tracked file, clang-tidy on every unit
#                             of build/compile_commands.json (so after release)
# MOEPS_CI_STAGES="release asan" runs only those (default: release format asan tsan minimal fuzz); MOEPS_JOBS=2.
set -euo pipefail
cd "$(dirname "$0")/.."
stages=${MOEPS_CI_STAGES:-release format asan tsan minimal fuzz}
bash scripts/setup.sh ci
declare -a summary=()
total_start=$(date +%s)
for stage in $stages; do
  script=scripts/ci_$stage.sh
  [ "$stage" = format ] && script=scripts/check_format.sh
  if [ ! -f "$script" ]; then
    summary+=("$(printf '%-8s skipped (no %s)' "$stage" "$script")")
    continue
  fi
  echo "=== $stage ($script)"
  start=$(date +%s)
  bash "$script"
  summary+=("$(printf '%-8s %5d s' "$stage" $(( $(date +%s) - start )))")
done
echo "=== stage times"
printf '  %s\n' "${summary[@]}"
printf '  %-8s %5d s\n' total $(( $(date +%s) - total_start ))
