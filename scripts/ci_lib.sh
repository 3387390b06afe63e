#!/usr/bin/env bash
# Shared by scripts/ci_*.sh: configure + build one CI configuration into its own build dir, quietly (the log is
# <dir>.log; its tail is printed on failure). Uses ccache when it is installed.
set -euo pipefail
MOEPS_JOBS=${MOEPS_JOBS:-2}
ci_launcher=()
if command -v ccache > /dev/null; then ci_launcher=(-DCMAKE_CXX_COMPILER_LAUNCHER=ccache); fi

# ci_configure DIR CMAKE_ARGS...
ci_configure() {
  local dir=$1; shift
  cmake -S . -B "$dir" "${ci_launcher[@]}" "$@" > "$dir.log" 2>&1 || { tail -40 "$dir.log"; return 1; }
}
# ci_build DIR [TARGETS...]
ci_build() {
  local dir=$1; shift
  local targets=()
  for t in "$@"; do targets+=(--target "$t"); done
  cmake --build "$dir" -j"$MOEPS_JOBS" "${targets[@]}" >> "$dir.log" 2>&1 || { grep -B2 -A12 -m5 'error' "$dir.log" | tail -80; return 1; }
}
# ci_ctest DIR CTEST_ARGS...
ci_ctest() {
  local dir=$1; shift
  (cd "$dir" && ctest --output-on-failure -j"$MOEPS_JOBS" "$@")
}
