#!/usr/bin/env python3
"""Per-method comparison of recorded runs on one task (bench/RESULTS.md, issue 13's comparison).

Reads each run's eval.json (the `moeps eval` protocol the training ends with: a grid of contexts, 100 draws per
context, the component means) and summary.json, and writes a markdown table with one row per run and one summary
row per method (median, and min-max over its seeds).

Table tennis (eval.json with a `table_tennis` object, 4-D contexts, so no heat map): a second table with the
strike statistics over the same draws (hit, table and opponent-half rates, landing distance, forehand and backhand
(context, component) pairs, hitting components per context, share of contexts with both strikes).

With --heatmaps PREFIX, also the success heat maps of the methods side by side (SVSL Fig. 2e/f): each method's
runs' success_heatmap.dat (written by the final evaluation of a task with 2-D contexts) averaged cell by cell over
its runs, in PREFIX.dat, PREFIX.gp and, where gnuplot is installed, PREFIX.png and PREFIX.svg.
With --landing PREFIX (table tennis), the landing offsets (landing - target of every (context, component) pair
that lands on the table, forehand and backhand coloured) of each method's runs pooled, side by side, with the
+-0.2 m success box: PREFIX.dat, PREFIX.gp, PREFIX.png, PREFIX.svg.

Usage: python3 bench/compare_methods.py [--heatmaps PREFIX] [--landing PREFIX] OUT.md METHOD=DIR_GLOB [...]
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
    ("punished_rate", "punished", "{:.3f}"),  # draws rejected before simulation; older eval.json files lack it
]

TT_COLUMNS = [  # (eval.json table_tennis key, header, format); shares are of the executed draws
    ("hit_rate", "hit", "{:.3f}"),
    ("table_rate", "on the table", "{:.3f}"),
    ("opponent_half_rate", "opponent half", "{:.3f}"),
    ("mean_landing_distance", "landing distance [m]", "{:.3f}"),
    ("forehand_pairs", "forehand pairs", "{:.0f}"),
    ("backhand_pairs", "backhand pairs", "{:.0f}"),
    ("hitting_components_per_context", "hitting comps/context", "{:.2f}"),
    ("both_strikes_share", "contexts with both strikes", "{:.3f}"),
]


def write_plot(prefix, what, body, width, height):
    """PREFIX.gp drawing the gnuplot commands body into PREFIX.png and PREFIX.svg; runs gnuplot where installed."""
    script = [f"# `gnuplot {prefix}.gp` writes {prefix}.png and {prefix}.svg ({what})",
              f"set terminal pngcairo size {width},{height} font 'DejaVu Sans,11' background rgb 'white'",
              f"set output '{prefix}.png'"] + body + ["unset output",
              f"set terminal svg size {width},{height} dynamic font 'DejaVu Sans,11' background rgb 'white'",
              f"set output '{prefix}.svg'"] + body + ["unset output"]
    with open(prefix + ".gp.tmp", "w") as f:
        f.write("\n".join(script) + "\n")
    os.replace(prefix + ".gp.tmp", prefix + ".gp")
    if shutil.which("gnuplot"):
        subprocess.run(["gnuplot", prefix + ".gp"], check=True)


def spread(values, f):
    """'median (min to max)' of a column's values, '–' when no run has the column."""
    if not values:
        return "–"
    return f"{f.format(statistics.median(values))} ({f.format(min(values))} to {f.format(max(values))})"


def table_tennis_values(e, where):
    """The TT_COLUMNS values of one eval.json's table_tennis object (both_strikes_share derived)."""
    t = dict(e["table_tennis"])
    if not t.get("contexts"):
        sys.exit(f"{where}: table_tennis.contexts is {t.get('contexts')!r}")
    t["both_strikes_share"] = t["contexts_with_both_strikes"] / t["contexts"]
    missing = [k for k, _, _ in TT_COLUMNS if k not in t]
    if missing:
        sys.exit(f"{where}: table_tennis has no {', '.join(missing)}")
    return t


def read_landing(path):
    """The landing points (dx, dy, side: 0 forehand, 1 backhand) of one landing_offsets.dat (its first block)."""
    points = []
    with open(path) as f:
        for line in f:
            line = line.strip()
            if line.startswith("# marks"):
                break
            if not line or line.startswith("#"):
                continue
            x, y, c = line.split()
            points.append((float(x), float(y), int(float(c))))
    return points


def write_landing(prefix, methods):
    """methods: [(name, dirs)]. Each method's runs' landing offsets pooled, one panel per method."""
    os.makedirs(os.path.dirname(prefix) or ".", exist_ok=True)
    blocks, titles = [], []
    for name, dirs in methods:
        pts = []
        for d in dirs:
            path = os.path.join(d, "landing_offsets.dat")
            if not os.path.isfile(path):
                sys.exit(f"--landing: no landing_offsets.dat in {d}")
            pts += read_landing(path)
        fore = sum(1 for p in pts if p[2] == 0)
        inside = sum(1 for p in pts if abs(p[0]) <= 0.2 and abs(p[1]) <= 0.2)
        runs = f"{len(dirs)} runs" if len(dirs) > 1 else os.path.basename(dirs[0])
        titles.append(f"{name} ({runs}): {len(pts)} landings, {fore} forehand, {inside} in the box")
        for side in (0, 1):  # one block per side (gnuplot index 2i, 2i + 1); a dummy far point keeps it non-empty
            rows = [f"{x:.10g} {y:.10g}" for x, y, c in pts if c == side] or ["1e9 1e9"]
            blocks.append("\n".join(rows))
    with open(prefix + ".dat.tmp", "w") as f:
        f.write("# landing - target [m], per method a forehand block then a backhand block: " + "; ".join(titles) + "\n")
        f.write("\n\n\n".join(blocks) + "\n")
    os.replace(prefix + ".dat.tmp", prefix + ".dat")
    k = len(methods)
    body = ["reset", "set encoding utf8", "set termoption noenhanced", "set xlabel 'dx [m]'", "set ylabel 'dy [m]'",
            "set xrange [-1.5:2.5]", "set yrange [-1.2:1.2]", "set size ratio -1", "set tics out",
            "set grid back lc rgb '#e0e0e0'", "set key top right", f"set multiplot layout 1,{k}",
            "set object 1 rect from -0.2,-0.2 to 0.2,0.2 front fs empty border lc rgb '#888888' dt 2 lw 1.5"]
    for i, t in enumerate(titles):
        body.append("set title '" + t.replace("'", "''") + "'")
        body.append(f"plot '{prefix}.dat' index {2 * i + 1} using 1:2 with points pt 7 ps 0.8 lc rgb '#ff7f0e' "
                    f"title 'backhand', '{prefix}.dat' index {2 * i} using 1:2 with points pt 7 ps 0.8 "
                    f"lc rgb '#1f77b4' title 'forehand'")
    body.append("unset multiplot")
    write_plot(prefix, "landing offsets side by side", body, 560 * k, 520)
    print("\n".join(titles))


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
    write_plot(prefix, "success heat maps side by side", body, 520 * k, 620)
    print("\n".join(titles))


def main(argv):
    heatmaps = landing = None
    while len(argv) >= 3 and argv[1] in ("--heatmaps", "--landing"):
        if argv[1] == "--heatmaps":
            heatmaps = argv[2]
        else:
            landing = argv[2]
        argv = argv[:1] + argv[3:]
    if len(argv) < 3:
        sys.exit(__doc__)
    out = argv[1]
    with_maps = []
    lines = ["| method | run | " + " | ".join(h for _, h, _ in COLUMNS) + " | env samples |",
             "|---|---|" + "---|" * len(COLUMNS) + "---|"]
    summary = []
    tt_lines, tt_summary = [], []
    for spec in argv[2:]:
        if "=" not in spec:
            sys.exit(f"argument '{spec}': expected METHOD=DIR_GLOB")
        method, pattern = spec.split("=", 1)
        dirs = sorted(d for d in glob.glob(pattern) if os.path.isfile(os.path.join(d, "eval.json")))
        if not dirs:
            sys.exit(f"{method}: no run with an eval.json matches '{pattern}'")
        values = {k: [] for k, _, _ in COLUMNS}
        tt_values = {k: [] for k, _, _ in TT_COLUMNS}
        for d in dirs:
            e = json.load(open(os.path.join(d, "eval.json")))
            if "table_tennis" in e:
                t = table_tennis_values(e, os.path.join(d, "eval.json"))
                for k, _, _ in TT_COLUMNS:
                    tt_values[k].append(t[k])
                tt_cells = " | ".join(f.format(t[k]) for k, _, f in TT_COLUMNS)
                tt_lines.append(f"| {method} | {os.path.basename(d)} | {tt_cells} |")
            s_path = os.path.join(d, "summary.json")
            samples = json.load(open(s_path)).get("env_samples", "") if os.path.isfile(s_path) else ""
            for k, _, _ in COLUMNS:
                if k in e:
                    values[k].append(e[k])
            cells = " | ".join(f.format(e[k]) if k in e else "–" for k, _, f in COLUMNS)
            lines.append(f"| {method} | {os.path.basename(d)} | {cells} | {samples} |")
        cells = " | ".join(spread(values[k], f) for k, _, f in COLUMNS)
        summary.append(f"| **{method}** | median (min to max) of {len(dirs)} | {cells} | |")
        n_tt = len(tt_values[TT_COLUMNS[0][0]])
        if n_tt not in (0, len(dirs)):
            sys.exit(f"{method}: {n_tt} of its {len(dirs)} runs have table-tennis statistics")
        if n_tt:
            cells = " | ".join(spread(tt_values[k], f) for k, _, f in TT_COLUMNS)
            tt_summary.append(f"| **{method}** | median (min to max) of {n_tt} | {cells} |")
        with_maps.append((method, dirs))
    lines += summary
    if tt_lines:
        lines += ["", "Table tennis, over the same draws:", "",
                  "| method | run | " + " | ".join(h for _, h, _ in TT_COLUMNS) + " |",
                  "|---|---|" + "---|" * len(TT_COLUMNS)] + tt_lines + tt_summary
    os.makedirs(os.path.dirname(out) or ".", exist_ok=True)
    with open(out + ".tmp", "w") as f:
        f.write("\n".join(lines) + "\n")
    os.replace(out + ".tmp", out)
    print("\n".join(summary + (["table tennis:"] + tt_summary if tt_summary else [])))
    if landing:
        write_landing(landing, with_maps)
    if heatmaps:
        missing = [d for _, dirs in with_maps for d in dirs if not os.path.isfile(os.path.join(d, "success_heatmap.dat"))]
        if missing:
            sys.exit(f"--heatmaps: no success_heatmap.dat in {', '.join(missing)}")
        write_heatmaps(heatmaps, with_maps)


if __name__ == "__main__":
    main(sys.argv)
