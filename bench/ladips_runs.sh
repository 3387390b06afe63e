#!/usr/bin/env bash
# Recorded runs of LaDiPS AS RECONSTRUCTED (objectives/ladips_step.h; not the authors' algorithm) on the planar
# reacher (bench/RESULTS.md, "LaDiPS, reconstructed"). The paper did not run LaDiPS on this task: its beer-pong
# bounds (SVSL Table 3: epsilon 0.1, epsilon_gating 0.05, alpha log 30) with HiREPS's 60 options, on SVSL's
# environment-sample budget (2,883,000 samples). What the paper does not give for this task is searched on seed 0,
# as for HiREPS: rollouts per iteration (1000, 3000; the iterations follow from the budget) x the gating's entropy
# bound alpha (log 30 as on beer pong, log 3). The best by the evaluation's mean reward then runs seeds
# 0..SEEDS-1 (seed 0 again, so that the seeds come from one build even if the search is older), and every run is
# reported.
# Two runs at a time (one rollout thread each).
# Usage: bash bench/ladips_runs.sh [OUT]   (default bench/results/planar-reacher-ladips); MOEPS (default
# ./build/moeps) is the binary. Whole runs go to out/ladips-runs/; OUT keeps table.md, runs.json and per run
# eval.json, summary.json, config.txt (and, for the seeds, metrics.csv: `moeps report` draws their curves).
set -euo pipefail
cd "$(dirname "$0")/.."
out=${1:-bench/results/planar-reacher-ladips}
moeps=${MOEPS:-./build/moeps}
seeds=${SEEDS:-5}
budget=2883000
mkdir -p "$out" out/ladips-runs
run() {  # phase samples alpha-count seed   (alpha = log of the count)
  local phase=$1 samples=$2 count=$3 seed=$4
  local name="$phase-n$samples-alog$count-seed$seed"
  local alpha
  alpha=$(python3 -c "import math; print(repr(math.log($count)))")
  local dir="out/ladips-runs/$name"
  rm -rf "$dir"
  /usr/bin/time -f "%U %M" -o "$dir.time" "$moeps" train --method ladips --task planar-reacher --out "$dir" \
    --seed "$seed" --set samples="$samples" --set iterations=$((budget / samples)) --set gating_entropy_min="$alpha" \
    --threads 1 --quiet --no-pictures > "$dir.log" 2>&1 || { cat "$dir.log"; exit 1; }
  mv "$dir.log" "$dir.time" "$dir/"
  mkdir -p "$out/$name"
  cp "$dir"/eval.json "$dir"/summary.json "$dir"/config.txt "$out/$name"/
  if [ "$phase" = seeds ]; then cp "$dir"/metrics.csv "$out/$name"/; fi  # the learning curves' data
  echo "done: $name"
}
pairs() {  # phase, then "samples count seed" triples, two at a time
  local phase=$1
  shift
  while [ $# -gt 0 ]; do
    run "$phase" $1 &
    if [ $# -gt 1 ]; then run "$phase" $2 & fi
    wait
    shift; [ $# -gt 0 ] && shift
  done
}
pairs search "1000 30 0" "3000 30 0" "1000 3 0" "3000 3 0"
read -r best_samples best_count < <(python3 - <<'PY'
import json
best = None
for n in (1000, 3000):
    for r in (30, 3):
        s = json.load(open(f"out/ladips-runs/search-n{n}-alog{r}-seed0/summary.json"))
        if best is None or s["eval"]["mean_reward"] > best[0]:
            best = (s["eval"]["mean_reward"], n, r)
print(best[1], best[2])
PY
)
echo "best: samples $best_samples, alpha log $best_count"
triples=()
for ((s = 0; s < seeds; ++s)); do triples+=("$best_samples $best_count $s"); done
pairs seeds "${triples[@]}"
python3 - "$out" "$best_samples" "$best_count" "$seeds" <<'PY'
import json, sys, glob, os
out, bn, br, seeds = sys.argv[1], int(sys.argv[2]), int(sys.argv[3]), int(sys.argv[4])
rows, runs = [], []
names = [f"search-n{n}-alog{r}-seed0" for n in (1000, 3000) for r in (30, 3)]
names += [f"seeds-n{bn}-alog{br}-seed{s}" for s in range(seeds)]
for name in names:
    d = f"out/ladips-runs/{name}"
    s = json.load(open(f"{d}/summary.json")); e = s["eval"]
    user_s, peak_kb = open(f"{d}/{name}.time").read().split()
    phase, n, r, seed = name.split("-")
    rows.append(f"| {phase} | {n[1:]} | log {r[4:]} | {seed[4:]} | {e['success_rate']:.3f} | {e['success_rate_025']:.3f} | "
                f"{e['covered_fraction']:.3f} | {e['components_per_context']:.2f} | {e['mean_reward']:.3f} | "
                f"{e['mixture_entropy']:.2f} | {s['rejected_steps']} | {s['env_samples']} | {float(user_s):.1f} |")
    runs.append({"run": name, "user_seconds": float(user_s), "peak_kb": int(peak_kb), "summary": s})
with open(f"{out}/table.md", "w") as f:
    f.write("| phase | samples/it | alpha | seed | success 0.1 | success 0.25 | covered | comps/context | mean reward | "
            "mixture entropy | rejected gating steps | env samples | user s |\n")
    f.write("|---|---|---|---|---|---|---|---|---|---|---|---|---|\n")
    f.write("\n".join(rows) + "\n")
json.dump(runs, open(f"{out}/runs.json", "w"), indent=1)
PY
echo "table: $out/table.md"
