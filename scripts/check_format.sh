#!/usr/bin/env bash
# Style and lint checks (CI stage "format"; fails on the first finding):
#   1. clang-format-14 --dry-run --Werror on every tracked C++ file (.clang-format);
#   2. clang-tidy-14 (.clang-tidy) on every translation unit in BUILD/compile_commands.json (default build/).
# To apply the format instead of checking it:
#   git ls-files '*.cc' '*.h' | xargs clang-format-14 -i
set -euo pipefail
cd "$(dirname "$0")/.."
build=${1:-build}
mapfile -t files < <(git ls-files '*.cc' '*.h')
echo "clang-format: ${#files[@]} files"
clang-format-14 --dry-run --Werror "${files[@]}"
if [ ! -f "$build/compile_commands.json" ]; then
  echo "clang-tidy: no $build/compile_commands.json (configure $build first)"; exit 1
fi
mapfile -t units < <(python3 -c 'import json, os, sys
root = os.getcwd() + "/"
for e in json.load(open(sys.argv[1])):
    f = os.path.realpath(os.path.join(e["directory"], e["file"]))
    if f.startswith(root) and "/build" not in f[len(root) - 1:]: print(f[len(root):])' "$build/compile_commands.json" | sort -u)
echo "clang-tidy: ${#units[@]} translation units"
printf '%s\n' "${units[@]}" | xargs -P "${MOEPS_JOBS:-2}" -n 4 clang-tidy-14 -p "$build" --quiet
