#!/usr/bin/env bash
# The main job on a fresh Debian 12 machine: set up, build, train an SVSL skill library on the planar reacher
# with the paper's preset (60 components, K = 350, H = 50), show progress, evaluate it, and write results and
# pictures to out/planar-reacher/. Run again: resumes (or, if finished, re-evaluates) the same run.
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/setup.sh
bash scripts/build.sh
out=out/planar-reacher
if [ -f "$out/checkpoint.txt" ]; then
  ./build/moeps train --out "$out" --resume
else
  ./build/moeps train --task planar-reacher --out "$out" "$@"
fi
./build/moeps validate --model "$out/model.txt" --json "$out/validate.json" > "$out/validate.txt" \
  && echo "numerical checks passed (table in $out/validate.txt)" \
  || { echo "numerical checks FAILED (see $out/validate.txt)"; exit 1; }
