# moeps picture script: `gnuplot bench/results/beerpong-hireps-prior30-seed0/success_heatmap.gp` writes bench/results/beerpong-hireps-prior30-seed0/success_heatmap.png and bench/results/beerpong-hireps-prior30-seed0/success_heatmap.svg
set terminal pngcairo size 820,720 enhanced font 'DejaVu Sans,11' background rgb 'white'
set output 'bench/results/beerpong-hireps-prior30-seed0/success_heatmap.png'
reset
set encoding utf8
set termoption noenhanced
set title 'success rate (ball on the cup floor at the last step), per context (mean 0.811)'
set xlabel 'context x'
set ylabel 'context y'
set cblabel 'success rate'
set cbrange [0:1]
set xrange [-0.3310344828:0.3310344828]
set yrange [-2.217241379:-1.182758621]
set palette defined (0 '#440154', 0.25 '#3b528b', 0.5 '#21908d', 0.75 '#5dc963', 1 '#fde725')
set tics out
set key off
set size ratio -1
plot 'bench/results/beerpong-hireps-prior30-seed0/success_heatmap.dat' using 1:2:3 with image
unset output
set terminal svg size 820,720 dynamic enhanced font 'DejaVu Sans,11' background rgb 'white'
set output 'bench/results/beerpong-hireps-prior30-seed0/success_heatmap.svg'
reset
set encoding utf8
set termoption noenhanced
set title 'success rate (ball on the cup floor at the last step), per context (mean 0.811)'
set xlabel 'context x'
set ylabel 'context y'
set cblabel 'success rate'
set cbrange [0:1]
set xrange [-0.3310344828:0.3310344828]
set yrange [-2.217241379:-1.182758621]
set palette defined (0 '#440154', 0.25 '#3b528b', 0.5 '#21908d', 0.75 '#5dc963', 1 '#fde725')
set tics out
set key off
set size ratio -1
plot 'bench/results/beerpong-hireps-prior30-seed0/success_heatmap.dat' using 1:2:3 with image
unset output
