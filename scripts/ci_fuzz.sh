#!/usr/bin/env bash
# Fuzzing for CI: builds the libFuzzer targets of fuzz/ with clang (build-fuzz/, ASan + UBSan, the optional
# backends off), runs each target for a bounded time, then replays every seed and regression input once.
# Exits non-zero on any finding (a crash, an escaped exception, a sanitizer report, a timeout, a leak, the
# memory limit) and on a build failure.
#
#   bash scripts/ci_fuzz.sh                  # every target, FUZZ_SECONDS (default 60) each, then the replay
#   FUZZ_SECONDS=600 bash scripts/ci_fuzz.sh fuzz_model   # one target, longer
#   FUZZ_SECONDS=0 bash scripts/ci_fuzz.sh   # replay only (the regression test)
#
# Environment: FUZZ_SECONDS (per target), FUZZ_BUILD (build directory, default build-fuzz), FUZZ_JOBS (build
# parallelism, default 2), CXX (default clang++, else clang++-14). Findings are written to
# $FUZZ_BUILD/artifacts/<target>/; the inputs the fuzzer discovers go to $FUZZ_BUILD/corpus/<target>/ (the
# repository's fuzz/corpus/ is read, never written). A finding is kept by minimising it
#   $FUZZ_BUILD/fuzz/<target> -minimize_crash=1 -runs=100000 -exact_artifact_path=fuzz/regressions/<target>/<name> <crash>
# and committing it with its fix.
set -euo pipefail

ROOT=$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)
BUILD=${FUZZ_BUILD:-$ROOT/build-fuzz}
SECONDS_EACH=${FUZZ_SECONDS:-60}
JOBS=${FUZZ_JOBS:-2}
if [[ -z "${CXX:-}" ]]; then
  if command -v clang++ >/dev/null; then CXX=clang++; else CXX=clang++-14; fi
fi
command -v "$CXX" >/dev/null || { echo "ci_fuzz: no clang++ (apt-get install clang libclang-rt-14-dev)" >&2; exit 2; }

ALL_TARGETS=(fuzz_config fuzz_model fuzz_checkpoint)
[[ -f "$ROOT/common/numbers.h" ]] && ALL_TARGETS+=(fuzz_numbers)
[[ -f "$ROOT/apps/app.h" ]] && ALL_TARGETS+=(fuzz_cli)
if [[ $# -gt 0 ]]; then TARGETS=("$@"); else TARGETS=("${ALL_TARGETS[@]}"); fi

LAUNCHER=()
command -v ccache >/dev/null && LAUNCHER=(-DCMAKE_CXX_COMPILER_LAUNCHER=ccache)
# Eigen's assertions stay on (no NDEBUG): an index error is a finding too.
SAN="-fsanitize=fuzzer-no-link,address,undefined -fno-sanitize-recover=undefined -fno-omit-frame-pointer"
mkdir -p "$BUILD"
cmake -S "$ROOT" -B "$BUILD" -DCMAKE_CXX_COMPILER="$CXX" "${LAUNCHER[@]}" \
  -DCMAKE_BUILD_TYPE=Fuzz -DCMAKE_CXX_FLAGS="-O1 -g $SAN" \
  -DCMAKE_EXE_LINKER_FLAGS="-fsanitize=address,undefined" -DCMAKE_SHARED_LINKER_FLAGS="-fsanitize=address,undefined" \
  -DMOEPS_FUZZ=ON -DBUILD_TESTING=OFF -DMOEPS_BUILD_BENCH=OFF \
  -DMOEPS_WITH_MUJOCO=OFF -DMOEPS_WITH_MPI=OFF -DMOEPS_WITH_IPOPT=OFF -DMOEPS_WITH_CERES=OFF -DMOEPS_WITH_NLOPT=OFF \
  >"$BUILD/configure.log" 2>&1 || { cat "$BUILD/configure.log" >&2; exit 2; }
cmake --build "$BUILD" -j"$JOBS" --target "${TARGETS[@]}"

export ASAN_OPTIONS=${ASAN_OPTIONS:-detect_leaks=1:abort_on_error=1}
export UBSAN_OPTIONS=${UBSAN_OPTIONS:-print_stacktrace=1:halt_on_error=1}
COMMON=(-timeout=10 -rss_limit_mb=2048 -malloc_limit_mb=2048 -print_final_stats=1)
status=0
for t in "${TARGETS[@]}"; do
  bin="$BUILD/fuzz/$t"
  seeds=()
  for d in "$ROOT/fuzz/corpus/$t" "$ROOT/fuzz/regressions/$t"; do [[ -d "$d" ]] && seeds+=("$d"); done
  dict=()
  [[ -f "$ROOT/fuzz/$t.dict" ]] && dict=(-dict="$ROOT/fuzz/$t.dict")
  mkdir -p "$BUILD/corpus/$t" "$BUILD/artifacts/$t"
  if [[ "$SECONDS_EACH" -gt 0 ]]; then
    echo "== $t: fuzzing for ${SECONDS_EACH} s"
    if ! "$bin" "${COMMON[@]}" "${dict[@]}" -max_total_time="$SECONDS_EACH" \
        -artifact_prefix="$BUILD/artifacts/$t/" "$BUILD/corpus/$t" "${seeds[@]}" 2>"$BUILD/$t.fuzz.log"; then
      echo "ci_fuzz: $t FOUND A PROBLEM (log: $BUILD/$t.fuzz.log; input in $BUILD/artifacts/$t/)" >&2
      tail -n 60 "$BUILD/$t.fuzz.log" >&2
      status=1
    else
      grep -E "^stat::number_of_executed_units|^#[0-9]+ *DONE" "$BUILD/$t.fuzz.log" | tail -n 2 || true
    fi
  fi
  # Replay: every committed seed and regression input once (-runs=0 executes the given corpus and stops).
  files=()
  for d in "${seeds[@]}"; do
    while IFS= read -r -d '' f; do files+=("$f"); done < <(find "$d" -type f -print0 | sort -z)
  done
  if [[ ${#files[@]} -gt 0 ]]; then
    echo "== $t: replaying ${#files[@]} committed inputs"
    if ! "$bin" "${COMMON[@]}" "${files[@]}" >"$BUILD/$t.replay.log" 2>&1; then
      echo "ci_fuzz: $t fails on a committed input (log: $BUILD/$t.replay.log)" >&2
      tail -n 60 "$BUILD/$t.replay.log" >&2
      status=1
    fi
  fi
done
if [[ $status -eq 0 ]]; then echo "ci_fuzz: no findings (${TARGETS[*]})"; fi
exit $status
