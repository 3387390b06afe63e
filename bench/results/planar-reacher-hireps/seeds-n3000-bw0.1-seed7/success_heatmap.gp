# moeps picture script: `gnuplot bench/results/planar-reacher-hireps/seeds-n3000-bw0.1-seed7/success_heatmap.gp` writes bench/results/planar-reacher-hireps/seeds-n3000-bw0.1-seed7/success_heatmap.png and bench/results/planar-reacher-hireps/seeds-n3000-bw0.1-seed7/success_heatmap.svg
set terminal pngcairo size 820,720 enhanced font 'DejaVu Sans,11' background rgb 'white'
set output 'bench/results/planar-reacher-hireps/seeds-n3000-bw0.1-seed7/success_heatmap.png'
reset
set encoding utf8
set termoption noenhanced
set title 'success rate (within 0.1 (no collision)), per context (mean 0.392)'
set xlabel 'context x'
set ylabel 'context y'
set cblabel 'success rate'
set cbrange [0:1]
set xrange [4.456896552:7.043103448]
set yrange [-6.206896552:6.206896552]
set palette defined (0 '#440154', 0.25 '#3b528b', 0.5 '#21908d', 0.75 '#5dc963', 1 '#fde725')
set tics out
set key off
plot 'bench/results/planar-reacher-hireps/seeds-n3000-bw0.1-seed7/success_heatmap.dat' using 1:2:3 with image
unset output
set terminal svg size 820,720 dynamic enhanced font 'DejaVu Sans,11' background rgb 'white'
set output 'bench/results/planar-reacher-hireps/seeds-n3000-bw0.1-seed7/success_heatmap.svg'
reset
set encoding utf8
set termoption noenhanced
set title 'success rate (within 0.1 (no collision)), per context (mean 0.392)'
set xlabel 'context x'
set ylabel 'context y'
set cblabel 'success rate'
set cbrange [0:1]
set xrange [4.456896552:7.043103448]
set yrange [-6.206896552:6.206896552]
set palette defined (0 '#440154', 0.25 '#3b528b', 0.5 '#21908d', 0.75 '#5dc963', 1 '#fde725')
set tics out
set key off
plot 'bench/results/planar-reacher-hireps/seeds-n3000-bw0.1-seed7/success_heatmap.dat' using 1:2:3 with image
unset output
