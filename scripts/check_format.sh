#!/usr/bin/env bash
# Style and lint checks (CI stage "format"). Both halves run to the end and list everything they find; the
# script fails if either found something.
#   1. format: clang-format-14 (.clang-format) on every tracked C++ file; lists the files it would change.
#   2. tidy:   clang-tidy-14 (.clang-tidy) on every translation unit of BUILD/compile_commands.json (default
#              build/; configure it first, and build it: some headers are generated), and on the tracked .cc files
#              that configuration does not compile (examples, fuzz targets, the no_<backend> stand-ins of the
#              backends it has), each with the flags of a unit from its own folder. Findings in headers are
#              listed once, not once per unit that includes the header.
# Usage: bash scripts/check_format.sh [--format-only | --tidy-only] [BUILD]
#   MOEPS_JOBS (default 2): clang-tidy processes in parallel.
#   MOEPS_TIDY_FILTER (a grep -E pattern): tidy only the units whose path matches (e.g. 'bench/|tests/test_io').
# To apply the format instead of checking it:
#   git ls-files '*.cc' '*.h' | xargs clang-format-14 -i
# The version matters: another clang-format than 14 formats some constructs differently.
set -euo pipefail
cd "$(dirname "$0")/.."
do_format=1 do_tidy=1
case "${1:-}" in
  --format-only) do_tidy=0; shift ;;
  --tidy-only) do_format=0; shift ;;
  -*) echo "usage: bash scripts/check_format.sh [--format-only | --tidy-only] [BUILD]" >&2; exit 2 ;;
esac
build=${1:-build}
failed=0

if [ "$do_format" = 1 ]; then
  command -v clang-format-14 > /dev/null || { echo "format: clang-format-14 not found (apt-get install clang-format-14)"; exit 1; }
  start=$(date +%s%N)
  mapfile -t files < <(git ls-files '*.cc' '*.h')
  # --dry-run reports each place as "FILE:LINE:COL: warning: code should be clang-formatted"; one call for all
  # files. It exits non-zero only when it cannot run (a broken .clang-format, a missing file).
  report=$(mktemp)
  if ! clang-format-14 --dry-run "${files[@]}" 2> "$report"; then
    echo "format: clang-format-14 failed:"; head -20 "$report"; rm -f "$report"; exit 1
  fi
  mapfile -t unformatted < <(sed -n 's/^\([^:]*\):[0-9]*:[0-9]*: \(error\|warning\): code should be clang-formatted.*/\1/p' "$report" |
                             uniq -c | awk '{printf "%s (%d place%s)\n", $2, $1, $1 == 1 ? "" : "s"}')
  rm -f "$report"
  ms=$(( ($(date +%s%N) - start) / 1000000 ))
  if [ "${#unformatted[@]}" -gt 0 ]; then
    echo "format: ${#unformatted[@]} of ${#files[@]} files are not formatted (clang-format-14, .clang-format):"
    printf '  %s\n' "${unformatted[@]}"
    echo "  see the changes: clang-format-14 FILE | diff FILE -"
    echo "  apply them:      git ls-files '*.cc' '*.h' | xargs clang-format-14 -i"
    failed=1
  else
    echo "format: all ${#files[@]} files formatted"
  fi
  echo "format: $(( ms / 1000 )).$(printf '%03d' $(( ms % 1000 ))) s"
fi

if [ "$do_tidy" = 1 ]; then
  command -v clang-tidy-14 > /dev/null || { echo "tidy: clang-tidy-14 not found (apt-get install clang-tidy-14)"; exit 1; }
  if [ ! -f "$build/compile_commands.json" ]; then
    echo "tidy: no $build/compile_commands.json (configure and build $build first)"; exit 1
  fi
  start=$(date +%s)
  work=$(mktemp -d)
  trap 'rm -rf "$work"' EXIT
  # A compile database with every unit of the build plus the tracked .cc files it does not compile.
  git ls-files '*.cc' > "$work/tracked"
  python3 - "$build/compile_commands.json" "$work" <<'EOF'
import json, os, shlex, sys
db_path, work = sys.argv[1], sys.argv[2]
root = os.getcwd() + "/"
entries, units = [], {}
for e in json.load(open(db_path)):
    f = os.path.realpath(os.path.join(e["directory"], e["file"]))
    if not f.startswith(root) or "/build" in f[len(root) - 1:]:
        continue
    rel = f[len(root):]
    if rel in units:
        continue
    e = dict(e, file=f)
    units[rel] = e
    entries.append(e)
built = sorted(units)
extra = []
for rel in open(os.path.join(work, "tracked")).read().split():
    if rel in units:
        continue
    # bench/torch/ needs LibTorch's headers (-DMOEPS_BENCH_TORCH=ON): checked only by a build that compiles it.
    if rel.startswith("bench/torch/"):
        continue
    folder = os.path.dirname(rel)
    same = [u for u in built if os.path.dirname(u) == folder]
    # Flags of a unit in the same folder; else of the unit with the most flags (every include path).
    ref = units[same[0]] if same else max(entries, key=lambda e: len(e.get("command", " ".join(e.get("arguments", [])))))
    args = ref["arguments"] if "arguments" in ref else shlex.split(ref["command"])
    new, skip = [], False
    for a in args:
        if skip:
            skip = False
            continue
        if a in ("-o", "-c"):
            skip = True
            continue
        if a == ref["file"] or os.path.realpath(os.path.join(ref["directory"], a)) == ref["file"]:
            continue
        new.append(a)
    f = root + rel
    entries.append({"directory": ref["directory"], "arguments": new + ["-c", f], "file": f})
    extra.append(rel)
json.dump(entries, open(os.path.join(work, "compile_commands.json"), "w"), indent=1)
open(os.path.join(work, "units"), "w").write("".join(u + "\n" for u in built + sorted(extra)))
print("tidy: %d translation units of %s, %d more tracked .cc files with a neighbour's flags" % (len(built), db_path, len(extra)))
EOF
  if [ -n "${MOEPS_TIDY_FILTER:-}" ]; then
    grep -E -- "$MOEPS_TIDY_FILTER" "$work/units" > "$work/units.kept" || true
    mv "$work/units.kept" "$work/units"
    echo "tidy: MOEPS_TIDY_FILTER='$MOEPS_TIDY_FILTER' keeps $(wc -l < "$work/units") units"
  fi
  # The build compiles with g++, whose default is C++17; clang-tidy's clang defaults to C++14.
  set +e
  xargs -P "${MOEPS_JOBS:-2}" -n 4 clang-tidy-14 -p "$work" --quiet --extra-arg=-std=gnu++17 < "$work/units" \
    > "$work/out" 2> "$work/err"
  rc=$?
  set -e
  # One line per finding, headers reached through the build tree's moeps/ link named by their source path.
  build_abs=$(cd "$build" && pwd)
  mapfile -t findings < <(grep -E '^[^ ].*:[0-9]+:[0-9]+: (warning|error): ' "$work/out" |
                          sed -e "s|^$build_abs/include/moeps/||" -e "s|^$PWD/||" | sort -u)
  if [ "${#findings[@]}" -gt 0 ] || [ "$rc" -ne 0 ]; then
    echo "tidy: ${#findings[@]} findings (clang-tidy-14, .clang-tidy):"
    printf '  %s\n' "${findings[@]}"
    grep -E '^Error while processing' "$work/err" | sed 's/^/  /' || true
    if [ "${#findings[@]}" -eq 0 ]; then
      echo "  clang-tidy-14 failed (exit $rc) without a finding; the start of its output:"
      head -20 "$work/err" | sed 's/^/  /'
    fi
    failed=1
  else
    echo "tidy: no finding"
  fi
  echo "tidy: $(( $(date +%s) - start )) s with ${MOEPS_JOBS:-2} jobs"
fi
exit $failed
