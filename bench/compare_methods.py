#!/usr/bin/env python3
"""Per-method comparison of recorded runs on one task (bench/RESULTS.md, issue 13's comparison).

Reads each run's eval.json (the `moeps eval` protocol the training ends with: a grid of contexts, 100 draws per
context, the component means) and summary.json, and writes a markdown table with one row per run and one summary
row per method (median, and min-max over its seeds).

Usage: python3 bench/compare_methods.py OUT.md METHOD=DIR_GLOB [METHOD=DIR_GLOB ...]
e.g.   python3 bench/compare_methods.py bench/results/compare-planar-reacher/table.md \
           svsl='bench/results/planar-reacher/svsl-seed*' hireps='bench/results/planar-reacher-hireps/seeds-*' \
           ladips='bench/results/planar-reacher-ladips/seeds-*'
"""
import glob
import json
import os
import statistics
import sys

COLUMNS = [  # (eval.json key, header, format)
    ("success_rate", "success 0.1", "{:.3f}"),
    ("success_rate_025", "success 0.25", "{:.3f}"),
    ("covered_fraction", "covered", "{:.3f}"),
    ("components_per_context", "comps/context", "{:.2f}"),
    ("mixture_entropy", "mixture entropy", "{:.2f}"),
    ("mean_reward", "mean reward", "{:.3f}"),
]


def main(argv):
    if len(argv) < 3:
        sys.exit(__doc__)
    out = argv[1]
    lines = ["| method | run | " + " | ".join(h for _, h, _ in COLUMNS) + " | env samples |",
             "|---|---|" + "---|" * len(COLUMNS) + "---|"]
    summary = []
    for spec in argv[2:]:
        if "=" not in spec:
            sys.exit(f"argument '{spec}': expected METHOD=DIR_GLOB")
        method, pattern = spec.split("=", 1)
        dirs = sorted(d for d in glob.glob(pattern) if os.path.isfile(os.path.join(d, "eval.json")))
        if not dirs:
            sys.exit(f"{method}: no run with an eval.json matches '{pattern}'")
        values = {k: [] for k, _, _ in COLUMNS}
        for d in dirs:
            e = json.load(open(os.path.join(d, "eval.json")))
            s_path = os.path.join(d, "summary.json")
            samples = json.load(open(s_path)).get("env_samples", "") if os.path.isfile(s_path) else ""
            for k, _, _ in COLUMNS:
                values[k].append(e[k])
            cells = " | ".join(f.format(e[k]) for k, _, f in COLUMNS)
            lines.append(f"| {method} | {os.path.basename(d)} | {cells} | {samples} |")
        cells = " | ".join(f"{f.format(statistics.median(values[k]))} ({f.format(min(values[k]))} to "
                           f"{f.format(max(values[k]))})" for k, _, f in COLUMNS)
        summary.append(f"| **{method}** | median (min to max) of {len(dirs)} | {cells} | |")
    lines += summary
    os.makedirs(os.path.dirname(out) or ".", exist_ok=True)
    with open(out + ".tmp", "w") as f:
        f.write("\n".join(lines) + "\n")
    os.replace(out + ".tmp", out)
    print("\n".join(summary))


if __name__ == "__main__":
    main(sys.argv)
