#!/usr/bin/env python3
"""Per-method comparison of recorded runs on one task (bench/RESULTS.md, issue 13's comparison).

Reads each run's eval.json (the `moeps eval` protocol the training ends with: a grid of contexts, 100 draws per
context, the component means) and summary.json, and writes a markdown table with one row per run and one summary
row per method (median, and min-max over its seeds).

With --heatmaps PREFIX, also the success heat maps of the methods side by side (SVSL Fig. 2e/f): each method's
runs' success_heatmap.dat (written by the final evaluation of a task with 2-D contexts) averaged cell by cell over
its runs, in PREFIX.dat, PREFIX.gp and, where gnuplot is installed, PREFIX.png and PREFIX.svg.

Usage: python3 bench/compare_methods.py [--heatmaps PREFIX] OUT.md METHOD=DIR_GLOB [METHOD=DIR_GLOB ...]
e.g.   python3 bench/compare_methods.py bench/results/compare-planar-reacher/table.md \
           svsl='bench/results/planar-reacher/svsl-seed*' hireps='bench/results/planar-reacher-hireps/seeds-*' \
           ladips='bench/results/planar-reacher-ladips/seeds-*'
"""
import glob
import json
import os
import shutil
import statistics
import subprocess
import sys

COLUMNS = [  # (eval.json key, header, format)
    ("success_rate", "success", "{:.3f}"),  # the task's own test (planar reacher: distance <= 0.1)
    ("success_rate_025", "distance <= 0.25", "{:.3f}"),
    ("covered_fraction", "covered", "{:.3f}"),
    ("components_per_context", "comps/context", "{:.2f}"),
    ("mixture_entropy", "mixture entropy", "{:.2f}"),
    ("mean_reward", "mean reward", "{:.3f}"),
]


def read_heatmap(path):
    """The cells (x, y, success) of one success_heatmap.dat, in file order."""
    cells = []
    with open(path) as f:
        for line in f:
            line = line.strip()
            if not line or line.startswith("#"):
                continue
            x, y, v = (float(t) for t in line.split())
            cells.append((x, y, v))
    if not cells:
        sys.exit(f"{path}: no cell")
    return cells


def mean_heatmap(dirs):
    """The cell-by-cell mean of the runs' heat maps (the grids must be the same)."""
    maps = [read_heatmap(os.path.join(d, "success_heatmap.dat")) for d in dirs]
    for d, m in zip(dirs, maps):
        if [c[:2] for c in m] != [c[:2] for c in maps[0]]:
            sys.exit(f"{d}/success_heatmap.dat: its grid differs from {dirs[0]}'s")
    return [(x, y, statistics.fmean(m[i][2] for m in maps)) for i, (x, y, _) in enumerate(maps[0])]


def write_heatmaps(prefix, methods):
    """methods: [(name, dirs)]. Writes PREFIX.dat (one index block per method), PREFIX.gp, and runs gnuplot."""
    os.makedirs(os.path.dirname(prefix) or ".", exist_ok=True)
    blocks, titles = [], []
    for name, dirs in methods:
        cells = mean_heatmap(dirs)
        mean = statistics.fmean(v for _, _, v in cells)
        runs = f"{len(dirs)} runs" if len(dirs) > 1 else os.path.basename(dirs[0])
        titles.append(f"{name} ({runs}): mean success {mean:.3f}")
        lines, last_y = [], None
        for x, y, v in cells:
            if last_y is not None and y != last_y:
                lines.append("")  # gnuplot's image needs one scan line per y
            lines.append(f"{x:.10g} {y:.10g} {v:.10g}")
            last_y = y
        blocks.append("\n".join(lines))
    xs = [x for x, _, _ in read_heatmap(os.path.join(methods[0][1][0], "success_heatmap.dat"))]
    ys = [y for _, y, _ in read_heatmap(os.path.join(methods[0][1][0], "success_heatmap.dat"))]
    hx = (max(xs) - min(xs)) / max(1, len(set(xs)) - 1) / 2
    hy = (max(ys) - min(ys)) / max(1, len(set(ys)) - 1) / 2
    with open(prefix + ".dat.tmp", "w") as f:
        f.write("# success per context, one index block per method: " + "; ".join(titles) + "\n")
        f.write("\n\n\n".join(blocks) + "\n")
    os.replace(prefix + ".dat.tmp", prefix + ".dat")
    k = len(methods)
    body = [
        "reset", "set encoding utf8", "set termoption noenhanced", "set xlabel 'context x'", "set ylabel 'context y'",
        "set cbrange [0:1]", f"set xrange [{min(xs) - hx:.10g}:{max(xs) + hx:.10g}]",
        f"set yrange [{min(ys) - hy:.10g}:{max(ys) + hy:.10g}]",
        "set palette defined (0 '#440154', 0.25 '#3b528b', 0.5 '#21908d', 0.75 '#5dc963', 1 '#fde725')",
        "set tics out", "set key off", "set size ratio -1", f"set multiplot layout 1,{k}",
    ]
    for i, t in enumerate(titles):
        body.append("set title '" + t.replace("'", "''") + "'")
        body.append(f"plot '{prefix}.dat' index {i} using 1:2:3 with image")
    body.append("unset multiplot")
    width = 520 * k
    script = [f"# `gnuplot {prefix}.gp` writes {prefix}.png and {prefix}.svg (success heat maps side by side)",
              f"set terminal pngcairo size {width},620 font 'DejaVu Sans,11' background rgb 'white'",
              f"set output '{prefix}.png'"] + body + ["unset output",
              f"set terminal svg size {width},620 dynamic font 'DejaVu Sans,11' background rgb 'white'",
              f"set output '{prefix}.svg'"] + body + ["unset output"]
    with open(prefix + ".gp.tmp", "w") as f:
        f.write("\n".join(script) + "\n")
    os.replace(prefix + ".gp.tmp", prefix + ".gp")
    if shutil.which("gnuplot"):
        subprocess.run(["gnuplot", prefix + ".gp"], check=True)
    print("\n".join(titles))


def main(argv):
    heatmaps = None
    if len(argv) >= 3 and argv[1] == "--heatmaps":
        heatmaps = argv[2]
        argv = argv[:1] + argv[3:]
    if len(argv) < 3:
        sys.exit(__doc__)
    out = argv[1]
    with_maps = []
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
        with_maps.append((method, dirs))
    lines += summary
    os.makedirs(os.path.dirname(out) or ".", exist_ok=True)
    with open(out + ".tmp", "w") as f:
        f.write("\n".join(lines) + "\n")
    os.replace(out + ".tmp", out)
    print("\n".join(summary))
    if heatmaps:
        missing = [d for _, dirs in with_maps for d in dirs if not os.path.isfile(os.path.join(d, "success_heatmap.dat"))]
        if missing:
            sys.exit(f"--heatmaps: no success_heatmap.dat in {', '.join(missing)}")
        write_heatmaps(heatmaps, with_maps)


if __name__ == "__main__":
    main(sys.argv)
