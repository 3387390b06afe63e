# `gnuplot bench/results/compare-beerpong/heatmaps.gp` writes bench/results/compare-beerpong/heatmaps.png and bench/results/compare-beerpong/heatmaps.svg (success heat maps side by side)
set terminal pngcairo size 2080,620 font 'DejaVu Sans,11' background rgb 'white'
set output 'bench/results/compare-beerpong/heatmaps.png'
reset
set encoding utf8
set termoption noenhanced
set xlabel 'context x'
set ylabel 'context y'
set cbrange [0:1]
set xrange [-0.3310344828:0.3310344828]
set yrange [-2.217241379:-1.182758621]
set palette defined (0 '#440154', 0.25 '#3b528b', 0.5 '#21908d', 0.75 '#5dc963', 1 '#fde725')
set tics out
set key off
set size ratio -1
set multiplot layout 1,4
set title 'svsl (beerpong-seed0): mean success 0.991'
plot 'bench/results/compare-beerpong/heatmaps.dat' index 0 using 1:2:3 with image
set title 'hireps (beerpong-hireps-prior30-seed0): mean success 0.811'
plot 'bench/results/compare-beerpong/heatmaps.dat' index 1 using 1:2:3 with image
set title 'hireps-n0-0 (beerpong-hireps-seed0): mean success 0.367'
plot 'bench/results/compare-beerpong/heatmaps.dat' index 2 using 1:2:3 with image
set title 'ladips (beerpong-ladips-seed0): mean success 0.735'
plot 'bench/results/compare-beerpong/heatmaps.dat' index 3 using 1:2:3 with image
unset multiplot
unset output
set terminal svg size 2080,620 dynamic font 'DejaVu Sans,11' background rgb 'white'
set output 'bench/results/compare-beerpong/heatmaps.svg'
reset
set encoding utf8
set termoption noenhanced
set xlabel 'context x'
set ylabel 'context y'
set cbrange [0:1]
set xrange [-0.3310344828:0.3310344828]
set yrange [-2.217241379:-1.182758621]
set palette defined (0 '#440154', 0.25 '#3b528b', 0.5 '#21908d', 0.75 '#5dc963', 1 '#fde725')
set tics out
set key off
set size ratio -1
set multiplot layout 1,4
set title 'svsl (beerpong-seed0): mean success 0.991'
plot 'bench/results/compare-beerpong/heatmaps.dat' index 0 using 1:2:3 with image
set title 'hireps (beerpong-hireps-prior30-seed0): mean success 0.811'
plot 'bench/results/compare-beerpong/heatmaps.dat' index 1 using 1:2:3 with image
set title 'hireps-n0-0 (beerpong-hireps-seed0): mean success 0.367'
plot 'bench/results/compare-beerpong/heatmaps.dat' index 2 using 1:2:3 with image
set title 'ladips (beerpong-ladips-seed0): mean success 0.735'
plot 'bench/results/compare-beerpong/heatmaps.dat' index 3 using 1:2:3 with image
unset multiplot
unset output
