#!/usr/bin/env bash
# Recorded HiREPS runs on the planar reacher (bench/RESULTS.md, "HiREPS, SVSL's baseline"): the paper's settings
# (SVSL Table 2: epsilon 0.5, kappa 0.99, 60 options, all from the start) on SVSL's environment-sample budget
# (2,883,180 samples there; here 2,883,000). The settings the paper does not give are searched on seed 0, as the
# paper searched HiREPS's hyperparameters on this task: rollouts per iteration (300, 1000, 3000; the iterations
# follow from the budget) x feature bandwidth (0.1, 0.25, 0.5 of the box's range). The best by the evaluation's
# mean reward then runs seeds 0-14 (SEEDS), and every run is reported (the paper reports the best of 15 seeds).
# Usage: bash bench/hireps_runs.sh [OUT]   (default bench/results/planar-reacher-hireps); needs ./build/moeps.
# Whole runs go to out/hireps-runs/; OUT keeps table.md, runs.json and per run eval.json, summary.json,
# config.txt (+ the pictures of the best seed).
set -euo pipefail
cd "$(dirname "$0")/.."
out=${1:-bench/results/planar-reacher-hireps}
budget=2883000
mkdir -p "$out" out/hireps-runs
runs_json="$out/runs.json.tmp"
echo "[" > "$runs_json"
first=1
table="$out/table.md.tmp"
{
  echo "| phase | samples/it | bandwidth | seed | success 0.1 | success 0.25 | covered | comps/context | options left | mean reward | mixture entropy | rejected | env samples | user s |"
  echo "|---|---|---|---|---|---|---|---|---|---|---|---|---|---|"
} > "$table"
run() {  # phase samples bandwidth seed
  local phase=$1 samples=$2 bw=$3 seed=$4
  local name="$phase-n$samples-bw$bw-seed$seed"
  local dir="out/hireps-runs/$name"
  rm -rf "$dir"
  /usr/bin/time -f "%U %M" -o "$dir.time" ./build/moeps train --method hireps --task planar-reacher --out "$dir" \
    --seed "$seed" --set samples="$samples" --set iterations=$((budget / samples)) --set feature_bandwidth="$bw" \
    --quiet --no-pictures > "$dir.log" 2>&1 || { cat "$dir.log"; exit 1; }
  read -r user_s peak_kb < "$dir.time"
  mv "$dir.log" "$dir.time" "$dir/"
  python3 - "$dir/summary.json" "$phase" "$samples" "$bw" "$seed" "$user_s" >> "$table" <<'PY'
import json, sys
s = json.load(open(sys.argv[1])); e = s["eval"]
print(f"| {sys.argv[2]} | {sys.argv[3]} | {sys.argv[4]} | {sys.argv[5]} | {e['success_rate']:.3f} | {e['success_rate_025']:.3f} | "
      f"{e['covered_fraction']:.3f} | {e['components_per_context']:.2f} | {s['options_left']} | {e['mean_reward']:.3f} | "
      f"{e['mixture_entropy']:.2f} | {s['rejected_steps']} | {s['env_samples']} | {float(sys.argv[6]):.1f} |")
PY
  [ $first = 1 ] || echo "," >> "$runs_json"
  first=0
  printf '{"phase": "%s", "samples": %s, "bandwidth": %s, "seed": %s, "user_seconds": %s, "peak_kb": %s, "summary": ' \
    "$phase" "$samples" "$bw" "$seed" "$user_s" "$peak_kb" >> "$runs_json"
  cat "$dir/summary.json" >> "$runs_json"
  echo "}" >> "$runs_json"
  mkdir -p "$out/$name"
  cp "$dir"/eval.json "$dir"/summary.json "$dir"/config.txt "$out/$name"/
  echo "done: $name"
}
best_reward=-1e300
for samples in 300 1000 3000; do
  for bw in 0.1 0.25 0.5; do
    run search "$samples" "$bw" 0
    r=$(python3 -c "import json;print(json.load(open('out/hireps-runs/search-n$samples-bw$bw-seed0/summary.json'))['eval']['mean_reward'])")
    if python3 -c "import sys; sys.exit(0 if float('$r') > float('$best_reward') else 1)"; then
      best_reward=$r best_samples=$samples best_bw=$bw
    fi
  done
done
echo "best of the search: samples $best_samples, bandwidth $best_bw (mean reward $best_reward)"
for seed in ${SEEDS:-$(seq 0 14)}; do
  run seeds "$best_samples" "$best_bw" "$seed"
done
echo "]" >> "$runs_json"
mv "$runs_json" "$out/runs.json"
mv "$table" "$out/table.md"
# The best seed's pictures (coverage, postures, success heat map) from moeps eval.
best=$(python3 - "$out/runs.json" <<'PY'
import json, sys
runs = [r for r in json.load(open(sys.argv[1])) if r["phase"] == "seeds"]
b = max(runs, key=lambda r: r["summary"]["eval"]["mean_reward"])
print(f"seeds-n{b['samples']}-bw{b['bandwidth']}-seed{b['seed']}")
PY
)
./build/moeps eval --model "out/hireps-runs/$best/model.txt" --task planar-reacher --out "$out/$best" > "$out/$best/eval.txt"
cp "out/hireps-runs/$best/model.txt" "$out/$best/"
echo "best seed: $best"
