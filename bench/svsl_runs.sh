#!/usr/bin/env bash
# Recorded SVSL training runs (the SVSL planar-reacher results in bench/RESULTS.md): the paper's preset on a task for seeds 0-4 (SEEDS), and
# without the responsibility terms (the ablation) for seeds 0-2 (ABLATION_SEEDS), one core each, evaluated
# with `moeps eval`'s protocol.
# Usage: bash bench/svsl_runs.sh [TASK] [OUT]   (default planar-reacher, bench/results/<TASK>)
# The whole runs go to out/svsl-runs/<TASK>/<variant>-seed<N>/; OUT keeps what is recorded in the repository:
# table.md, runs.json, and per run eval.json, summary.json, config.txt (+ the PNG pictures of seed 0).
# Needs a built ./build/moeps.
set -euo pipefail
cd "$(dirname "$0")/.."
task=${1:-planar-reacher}
out=${2:-bench/results/$task}
mkdir -p "$out"
runs_json="$out/runs.json.tmp"
echo "[" > "$runs_json"
first=1
table="$out/table.md.tmp"
{
  echo "| variant | seed | success 0.1 | success 0.25 | covered | comps/context | kept | mean reward | mixture entropy | rejected | env samples | train s (wall) | user s | peak MB |"
  echo "|---|---|---|---|---|---|---|---|---|---|---|---|---|---|"
} > "$table"
for variant in svsl ablation; do
  seeds=${SEEDS:-0 1 2 3 4}
  [ "$variant" = ablation ] && seeds=${ABLATION_SEEDS:-0 1 2}
  for seed in $seeds; do
    dir="out/svsl-runs/$task/$variant-seed$seed"
    rm -rf "$dir"
    mkdir -p "$(dirname "$dir")"
    extra=()
    pics=()
    [ "$variant" = ablation ] && extra=(--set use_responsibilities=false)
    [ "$seed" != 0 ] && pics=(--no-pictures)
    /usr/bin/time -f "%U %M" -o "$dir.time" ./build/moeps train --task "$task" --out "$dir" --seed "$seed" --quiet \
      "${extra[@]}" "${pics[@]}" > "$dir.log" 2>&1 || { cat "$dir.log"; exit 1; }
    read -r user_s peak_kb < "$dir.time"
    mv "$dir.log" "$dir.time" "$dir/"
    s="$dir/summary.json"
    # Pull the fields out of summary.json (flat numbers; python3 is part of Debian's base system).
    python3 - "$s" "$variant" "$seed" "$user_s" "$peak_kb" >> "$table" <<'EOF'
import json, sys
s = json.load(open(sys.argv[1])); e = s["eval"]
print(f"| {sys.argv[2]} | {sys.argv[3]} | {e['success_rate']:.3f} | {e['success_rate_025']:.3f} | {e['covered_fraction']:.3f} | "
      f"{e['components_per_context']:.2f} | {s['components']} | {e['mean_reward']:.3f} | {e['mixture_entropy']:.2f} | "
      f"{s['rejected_steps']} | {s['env_samples']} | {s['seconds']:.1f} | {float(sys.argv[4]):.1f} | {int(sys.argv[5]) / 1024:.0f} |")
EOF
    [ $first = 1 ] || echo "," >> "$runs_json"
    first=0
    printf '{"variant": "%s", "seed": %s, "user_seconds": %s, "peak_kb": %s, "summary": ' "$variant" "$seed" "$user_s" "$peak_kb" >> "$runs_json"
    cat "$s" >> "$runs_json"
    echo "}" >> "$runs_json"
    keep="$out/$variant-seed$seed"
    rm -rf "$keep"
    mkdir -p "$keep"
    cp "$dir"/eval.json "$dir"/summary.json "$dir"/config.txt "$keep"/
    cp "$dir"/*.png "$keep"/ 2>/dev/null || true
    echo "done: $variant seed $seed"
  done
done
echo "]" >> "$runs_json"
mv "$runs_json" "$out/runs.json"
mv "$table" "$out/table.md"
cat "$out/table.md"
