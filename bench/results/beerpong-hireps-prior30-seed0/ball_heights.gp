# moeps picture script: `gnuplot bench/results/beerpong-hireps-prior30-seed0/ball_heights.gp` writes bench/results/beerpong-hireps-prior30-seed0/ball_heights.png and bench/results/beerpong-hireps-prior30-seed0/ball_heights.svg
set terminal pngcairo size 900,560 enhanced font 'DejaVu Sans,11' background rgb 'white'
set output 'bench/results/beerpong-hireps-prior30-seed0/ball_heights.png'
reset
set encoding utf8
set termoption noenhanced
set linetype 1 lc rgb '#1f77b4' lw 1.5 pt 7
set linetype 2 lc rgb '#ff7f0e' lw 1.5 pt 7
set linetype 3 lc rgb '#9467bd' lw 1.5 pt 7
set linetype 4 lc rgb '#8c564b' lw 1.5 pt 7
set linetype 5 lc rgb '#e377c2' lw 1.5 pt 7
set linetype 6 lc rgb '#17becf' lw 1.5 pt 7
set linetype 7 lc rgb '#bcbd22' lw 1.5 pt 7
set linetype 8 lc rgb '#393b79' lw 1.5 pt 7
set linetype 9 lc rgb '#7f7f7f' lw 1.5 pt 7
set linetype cycle 9
set title 'ball height, 20 draws at the cup position (0, -1.7), one colour per component; 7 in the cup'
set xlabel 'time [s]'
set ylabel 'ball z [m]'
set grid back lt 1 lc rgb '#dddddd' lw 1 dt 1
set key off
plot for [i=0:19] 'bench/results/beerpong-hireps-prior30-seed0/ball_heights.dat' index i using 1:2:(int($3) % 9 + 1) with lines lc variable lw 1.5
unset output
set terminal svg size 900,560 dynamic enhanced font 'DejaVu Sans,11' background rgb 'white'
set output 'bench/results/beerpong-hireps-prior30-seed0/ball_heights.svg'
reset
set encoding utf8
set termoption noenhanced
set linetype 1 lc rgb '#1f77b4' lw 1.5 pt 7
set linetype 2 lc rgb '#ff7f0e' lw 1.5 pt 7
set linetype 3 lc rgb '#9467bd' lw 1.5 pt 7
set linetype 4 lc rgb '#8c564b' lw 1.5 pt 7
set linetype 5 lc rgb '#e377c2' lw 1.5 pt 7
set linetype 6 lc rgb '#17becf' lw 1.5 pt 7
set linetype 7 lc rgb '#bcbd22' lw 1.5 pt 7
set linetype 8 lc rgb '#393b79' lw 1.5 pt 7
set linetype 9 lc rgb '#7f7f7f' lw 1.5 pt 7
set linetype cycle 9
set title 'ball height, 20 draws at the cup position (0, -1.7), one colour per component; 7 in the cup'
set xlabel 'time [s]'
set ylabel 'ball z [m]'
set grid back lt 1 lc rgb '#dddddd' lw 1 dt 1
set key off
plot for [i=0:19] 'bench/results/beerpong-hireps-prior30-seed0/ball_heights.dat' index i using 1:2:(int($3) % 9 + 1) with lines lc variable lw 1.5
unset output
