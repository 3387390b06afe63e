# moeps picture script: `gnuplot bench/results/beerpong-ladips-seed0/context_coverage.gp` writes bench/results/beerpong-ladips-seed0/context_coverage.png and bench/results/beerpong-ladips-seed0/context_coverage.svg
set terminal pngcairo size 673,900 enhanced font 'DejaVu Sans,11' background rgb 'white'
set output 'bench/results/beerpong-ladips-seed0/context_coverage.png'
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
set title "context coverage: 2σ ellipses of π(c|o)\n70 components, line width ∝ π(o)"
set xlabel 'context c1'
set ylabel 'context c2'
set size ratio -1
set grid back lt 1 lc rgb '#dddddd' lw 1 dt 1
set xrange [-277.0534857:432.7422036]
set yrange [-71.18145479:1026.342988]
set object 1 rect from -0.32,-2.2 to 0.32,-1.2 behind fc rgb '#f2f2f2' fs solid 1.0 noborder
set object 2 rect from -0.32,-2.2 to 0.32,-1.2 front fs empty border lc rgb '#333333' lw 1.5 dt 2
set key off
plot \
  'bench/results/beerpong-ladips-seed0/context_coverage.dat' index 0 using 1:2 with lines lt 1 lw 0.8 notitle, \
  'bench/results/beerpong-ladips-seed0/context_coverage.dat' index 1 using 1:2 with lines lt 2 lw 0.8 notitle, \
  'bench/results/beerpong-ladips-seed0/context_coverage.dat' index 2 using 1:2 with lines lt 3 lw 0.8 notitle, \
  'bench/results/beerpong-ladips-seed0/context_coverage.dat' index 3 using 1:2 with lines lt 4 lw 0.8 notitle, \
  'bench/results/beerpong-ladips-seed0/context_coverage.dat' index 4 using 1:2 with lines lt 5 lw 0.8 notitle, \
  'bench/results/beerpong-ladips-seed0/context_coverage.dat' index 5 using 1:2 with lines lt 6 lw 0.8 notitle, \
  'bench/results/beerpong-ladips-seed0/context_coverage.dat' index 6 using 1:2 with lines lt 7 lw 0.8 notitle, \
  'bench/results/beerpong-ladips-seed0/context_coverage.dat' index 7 using 1:2 with lines lt 8 lw 0.8 notitle, \
  'bench/results/beerpong-ladips-seed0/context_coverage.dat' index 8 using 1:2 with lines lt 9 lw 0.8 notitle, \
  'bench/results/beerpong-ladips-seed0/context_coverage.dat' index 9 using 1:2 with lines lt 1 lw 0.8 notitle, \
  'bench/results/beerpong-ladips-seed0/context_coverage.dat' index 10 using 1:2 with lines lt 2 lw 0.8 notitle, \
  'bench/results/beerpong-ladips-seed0/context_coverage.dat' index 11 using 1:2 with lines lt 3 lw 0.8 notitle, \
  'bench/results/beerpong-ladips-seed0/context_coverage.dat' index 12 using 1:2 with lines lt 4 lw 0.8 notitle, \
  'bench/results/beerpong-ladips-seed0/context_coverage.dat' index 13 using 1:2 with lines lt 5 lw 0.8 notitle, \
  'bench/results/beerpong-ladips-seed0/context_coverage.dat' index 14 using 1:2 with lines lt 6 lw 0.8 notitle, \
  'bench/results/beerpong-ladips-seed0/context_coverage.dat' index 15 using 1:2 with lines lt 7 lw 0.8 notitle, \
  'bench/results/beerpong-ladips-seed0/context_coverage.dat' index 16 using 1:2 with lines lt 8 lw 0.8 notitle, \
  'bench/results/beerpong-ladips-seed0/context_coverage.dat' index 17 using 1:2 with lines lt 9 lw 0.8 notitle, \
  'bench/results/beerpong-ladips-seed0/context_coverage.dat' index 18 using 1:2 with lines lt 1 lw 0.8 notitle, \
  'bench/results/beerpong-ladips-seed0/context_coverage.dat' index 19 using 1:2 with lines lt 2 lw 0.8 notitle, \
  'bench/results/beerpong-ladips-seed0/context_coverage.dat' index 20 using 1:2 with lines lt 3 lw 0.8 notitle, \
  'bench/results/beerpong-ladips-seed0/context_coverage.dat' index 21 using 1:2 with lines lt 4 lw 0.8 notitle, \
  'bench/results/beerpong-ladips-seed0/context_coverage.dat' index 22 using 1:2 with lines lt 5 lw 0.8 notitle, \
  'bench/results/beerpong-ladips-seed0/context_coverage.dat' index 23 using 1:2 with lines lt 6 lw 0.8 notitle, \
  'bench/results/beerpong-ladips-seed0/context_coverage.dat' index 24 using 1:2 with lines lt 7 lw 0.8 notitle, \
  'bench/results/beerpong-ladips-seed0/context_coverage.dat' index 25 using 1:2 with lines lt 8 lw 0.8 notitle, \
  'bench/results/beerpong-ladips-seed0/context_coverage.dat' index 26 using 1:2 with lines lt 9 lw 0.8 notitle, \
  'bench/results/beerpong-ladips-seed0/context_coverage.dat' index 27 using 1:2 with lines lt 1 lw 0.8 notitle, \
  'bench/results/beerpong-ladips-seed0/context_coverage.dat' index 28 using 1:2 with lines lt 2 lw 0.8 notitle, \
  'bench/results/beerpong-ladips-seed0/context_coverage.dat' index 29 using 1:2 with lines lt 3 lw 0.8 notitle, \
  'bench/results/beerpong-ladips-seed0/context_coverage.dat' index 30 using 1:2 with lines lt 4 lw 0.8 notitle, \
  'bench/results/beerpong-ladips-seed0/context_coverage.dat' index 31 using 1:2 with lines lt 5 lw 0.8 notitle, \
  'bench/results/beerpong-ladips-seed0/context_coverage.dat' index 32 using 1:2 with lines lt 6 lw 0.8 notitle, \
  'bench/results/beerpong-ladips-seed0/context_coverage.dat' index 33 using 1:2 with lines lt 7 lw 0.8 notitle, \
  'bench/results/beerpong-ladips-seed0/context_coverage.dat' index 34 using 1:2 with lines lt 8 lw 0.8 notitle, \
  'bench/results/beerpong-ladips-seed0/context_coverage.dat' index 35 using 1:2 with lines lt 9 lw 0.8 notitle, \
  'bench/results/beerpong-ladips-seed0/context_coverage.dat' index 36 using 1:2 with lines lt 1 lw 0.8 notitle, \
  'bench/results/beerpong-ladips-seed0/context_coverage.dat' index 37 using 1:2 with lines lt 2 lw 0.8 notitle, \
  'bench/results/beerpong-ladips-seed0/context_coverage.dat' index 38 using 1:2 with lines lt 3 lw 4 notitle, \
  'bench/results/beerpong-ladips-seed0/context_coverage.dat' index 39 using 1:2 with lines lt 4 lw 0.8 notitle, \
  'bench/results/beerpong-ladips-seed0/context_coverage.dat' index 40 using 1:2 with lines lt 5 lw 0.8 notitle, \
  'bench/results/beerpong-ladips-seed0/context_coverage.dat' index 41 using 1:2 with lines lt 6 lw 0.8 notitle, \
  'bench/results/beerpong-ladips-seed0/context_coverage.dat' index 42 using 1:2 with lines lt 7 lw 0.8 notitle, \
  'bench/results/beerpong-ladips-seed0/context_coverage.dat' index 43 using 1:2 with lines lt 8 lw 0.8 notitle, \
  'bench/results/beerpong-ladips-seed0/context_coverage.dat' index 44 using 1:2 with lines lt 9 lw 0.8 notitle, \
  'bench/results/beerpong-ladips-seed0/context_coverage.dat' index 45 using 1:2 with lines lt 1 lw 0.8 notitle, \
  'bench/results/beerpong-ladips-seed0/context_coverage.dat' index 46 using 1:2 with lines lt 2 lw 0.8 notitle, \
  'bench/results/beerpong-ladips-seed0/context_coverage.dat' index 47 using 1:2 with lines lt 3 lw 0.8 notitle, \
  'bench/results/beerpong-ladips-seed0/context_coverage.dat' index 48 using 1:2 with lines lt 4 lw 0.8 notitle, \
  'bench/results/beerpong-ladips-seed0/context_coverage.dat' index 49 using 1:2 with lines lt 5 lw 0.8 notitle, \
  'bench/results/beerpong-ladips-seed0/context_coverage.dat' index 50 using 1:2 with lines lt 6 lw 0.8 notitle, \
  'bench/results/beerpong-ladips-seed0/context_coverage.dat' index 51 using 1:2 with lines lt 7 lw 0.8 notitle, \
  'bench/results/beerpong-ladips-seed0/context_coverage.dat' index 52 using 1:2 with lines lt 8 lw 0.8 notitle, \
  'bench/results/beerpong-ladips-seed0/context_coverage.dat' index 53 using 1:2 with lines lt 9 lw 0.8 notitle, \
  'bench/results/beerpong-ladips-seed0/context_coverage.dat' index 54 using 1:2 with lines lt 1 lw 0.8 notitle, \
  'bench/results/beerpong-ladips-seed0/context_coverage.dat' index 55 using 1:2 with lines lt 2 lw 0.8 notitle, \
  'bench/results/beerpong-ladips-seed0/context_coverage.dat' index 56 using 1:2 with lines lt 3 lw 0.8 notitle, \
  'bench/results/beerpong-ladips-seed0/context_coverage.dat' index 57 using 1:2 with lines lt 4 lw 0.8 notitle, \
  'bench/results/beerpong-ladips-seed0/context_coverage.dat' index 58 using 1:2 with lines lt 5 lw 0.8 notitle, \
  'bench/results/beerpong-ladips-seed0/context_coverage.dat' index 59 using 1:2 with lines lt 6 lw 0.8 notitle, \
  'bench/results/beerpong-ladips-seed0/context_coverage.dat' index 60 using 1:2 with lines lt 7 lw 0.8 notitle, \
  'bench/results/beerpong-ladips-seed0/context_coverage.dat' index 61 using 1:2 with lines lt 8 lw 0.8 notitle, \
  'bench/results/beerpong-ladips-seed0/context_coverage.dat' index 62 using 1:2 with lines lt 9 lw 0.8 notitle, \
  'bench/results/beerpong-ladips-seed0/context_coverage.dat' index 63 using 1:2 with lines lt 1 lw 0.8 notitle, \
  'bench/results/beerpong-ladips-seed0/context_coverage.dat' index 64 using 1:2 with lines lt 2 lw 0.8 notitle, \
  'bench/results/beerpong-ladips-seed0/context_coverage.dat' index 65 using 1:2 with lines lt 3 lw 0.8 notitle, \
  'bench/results/beerpong-ladips-seed0/context_coverage.dat' index 66 using 1:2 with lines lt 4 lw 0.8 notitle, \
  'bench/results/beerpong-ladips-seed0/context_coverage.dat' index 67 using 1:2 with lines lt 5 lw 0.8 notitle, \
  'bench/results/beerpong-ladips-seed0/context_coverage.dat' index 68 using 1:2 with lines lt 6 lw 0.8 notitle, \
  'bench/results/beerpong-ladips-seed0/context_coverage.dat' index 69 using 1:2 with lines lt 7 lw 0.8 notitle, \
  'bench/results/beerpong-ladips-seed0/context_coverage.dat' index 70 using 1:2:(int($3) % 9 + 1) with points pt 7 ps 0.8 lc variable notitle
unset output
set terminal svg size 673,900 dynamic enhanced font 'DejaVu Sans,11' background rgb 'white'
set output 'bench/results/beerpong-ladips-seed0/context_coverage.svg'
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
set title "context coverage: 2σ ellipses of π(c|o)\n70 components, line width ∝ π(o)"
set xlabel 'context c1'
set ylabel 'context c2'
set size ratio -1
set grid back lt 1 lc rgb '#dddddd' lw 1 dt 1
set xrange [-277.0534857:432.7422036]
set yrange [-71.18145479:1026.342988]
set object 1 rect from -0.32,-2.2 to 0.32,-1.2 behind fc rgb '#f2f2f2' fs solid 1.0 noborder
set object 2 rect from -0.32,-2.2 to 0.32,-1.2 front fs empty border lc rgb '#333333' lw 1.5 dt 2
set key off
plot \
  'bench/results/beerpong-ladips-seed0/context_coverage.dat' index 0 using 1:2 with lines lt 1 lw 0.8 notitle, \
  'bench/results/beerpong-ladips-seed0/context_coverage.dat' index 1 using 1:2 with lines lt 2 lw 0.8 notitle, \
  'bench/results/beerpong-ladips-seed0/context_coverage.dat' index 2 using 1:2 with lines lt 3 lw 0.8 notitle, \
  'bench/results/beerpong-ladips-seed0/context_coverage.dat' index 3 using 1:2 with lines lt 4 lw 0.8 notitle, \
  'bench/results/beerpong-ladips-seed0/context_coverage.dat' index 4 using 1:2 with lines lt 5 lw 0.8 notitle, \
  'bench/results/beerpong-ladips-seed0/context_coverage.dat' index 5 using 1:2 with lines lt 6 lw 0.8 notitle, \
  'bench/results/beerpong-ladips-seed0/context_coverage.dat' index 6 using 1:2 with lines lt 7 lw 0.8 notitle, \
  'bench/results/beerpong-ladips-seed0/context_coverage.dat' index 7 using 1:2 with lines lt 8 lw 0.8 notitle, \
  'bench/results/beerpong-ladips-seed0/context_coverage.dat' index 8 using 1:2 with lines lt 9 lw 0.8 notitle, \
  'bench/results/beerpong-ladips-seed0/context_coverage.dat' index 9 using 1:2 with lines lt 1 lw 0.8 notitle, \
  'bench/results/beerpong-ladips-seed0/context_coverage.dat' index 10 using 1:2 with lines lt 2 lw 0.8 notitle, \
  'bench/results/beerpong-ladips-seed0/context_coverage.dat' index 11 using 1:2 with lines lt 3 lw 0.8 notitle, \
  'bench/results/beerpong-ladips-seed0/context_coverage.dat' index 12 using 1:2 with lines lt 4 lw 0.8 notitle, \
  'bench/results/beerpong-ladips-seed0/context_coverage.dat' index 13 using 1:2 with lines lt 5 lw 0.8 notitle, \
  'bench/results/beerpong-ladips-seed0/context_coverage.dat' index 14 using 1:2 with lines lt 6 lw 0.8 notitle, \
  'bench/results/beerpong-ladips-seed0/context_coverage.dat' index 15 using 1:2 with lines lt 7 lw 0.8 notitle, \
  'bench/results/beerpong-ladips-seed0/context_coverage.dat' index 16 using 1:2 with lines lt 8 lw 0.8 notitle, \
  'bench/results/beerpong-ladips-seed0/context_coverage.dat' index 17 using 1:2 with lines lt 9 lw 0.8 notitle, \
  'bench/results/beerpong-ladips-seed0/context_coverage.dat' index 18 using 1:2 with lines lt 1 lw 0.8 notitle, \
  'bench/results/beerpong-ladips-seed0/context_coverage.dat' index 19 using 1:2 with lines lt 2 lw 0.8 notitle, \
  'bench/results/beerpong-ladips-seed0/context_coverage.dat' index 20 using 1:2 with lines lt 3 lw 0.8 notitle, \
  'bench/results/beerpong-ladips-seed0/context_coverage.dat' index 21 using 1:2 with lines lt 4 lw 0.8 notitle, \
  'bench/results/beerpong-ladips-seed0/context_coverage.dat' index 22 using 1:2 with lines lt 5 lw 0.8 notitle, \
  'bench/results/beerpong-ladips-seed0/context_coverage.dat' index 23 using 1:2 with lines lt 6 lw 0.8 notitle, \
  'bench/results/beerpong-ladips-seed0/context_coverage.dat' index 24 using 1:2 with lines lt 7 lw 0.8 notitle, \
  'bench/results/beerpong-ladips-seed0/context_coverage.dat' index 25 using 1:2 with lines lt 8 lw 0.8 notitle, \
  'bench/results/beerpong-ladips-seed0/context_coverage.dat' index 26 using 1:2 with lines lt 9 lw 0.8 notitle, \
  'bench/results/beerpong-ladips-seed0/context_coverage.dat' index 27 using 1:2 with lines lt 1 lw 0.8 notitle, \
  'bench/results/beerpong-ladips-seed0/context_coverage.dat' index 28 using 1:2 with lines lt 2 lw 0.8 notitle, \
  'bench/results/beerpong-ladips-seed0/context_coverage.dat' index 29 using 1:2 with lines lt 3 lw 0.8 notitle, \
  'bench/results/beerpong-ladips-seed0/context_coverage.dat' index 30 using 1:2 with lines lt 4 lw 0.8 notitle, \
  'bench/results/beerpong-ladips-seed0/context_coverage.dat' index 31 using 1:2 with lines lt 5 lw 0.8 notitle, \
  'bench/results/beerpong-ladips-seed0/context_coverage.dat' index 32 using 1:2 with lines lt 6 lw 0.8 notitle, \
  'bench/results/beerpong-ladips-seed0/context_coverage.dat' index 33 using 1:2 with lines lt 7 lw 0.8 notitle, \
  'bench/results/beerpong-ladips-seed0/context_coverage.dat' index 34 using 1:2 with lines lt 8 lw 0.8 notitle, \
  'bench/results/beerpong-ladips-seed0/context_coverage.dat' index 35 using 1:2 with lines lt 9 lw 0.8 notitle, \
  'bench/results/beerpong-ladips-seed0/context_coverage.dat' index 36 using 1:2 with lines lt 1 lw 0.8 notitle, \
  'bench/results/beerpong-ladips-seed0/context_coverage.dat' index 37 using 1:2 with lines lt 2 lw 0.8 notitle, \
  'bench/results/beerpong-ladips-seed0/context_coverage.dat' index 38 using 1:2 with lines lt 3 lw 4 notitle, \
  'bench/results/beerpong-ladips-seed0/context_coverage.dat' index 39 using 1:2 with lines lt 4 lw 0.8 notitle, \
  'bench/results/beerpong-ladips-seed0/context_coverage.dat' index 40 using 1:2 with lines lt 5 lw 0.8 notitle, \
  'bench/results/beerpong-ladips-seed0/context_coverage.dat' index 41 using 1:2 with lines lt 6 lw 0.8 notitle, \
  'bench/results/beerpong-ladips-seed0/context_coverage.dat' index 42 using 1:2 with lines lt 7 lw 0.8 notitle, \
  'bench/results/beerpong-ladips-seed0/context_coverage.dat' index 43 using 1:2 with lines lt 8 lw 0.8 notitle, \
  'bench/results/beerpong-ladips-seed0/context_coverage.dat' index 44 using 1:2 with lines lt 9 lw 0.8 notitle, \
  'bench/results/beerpong-ladips-seed0/context_coverage.dat' index 45 using 1:2 with lines lt 1 lw 0.8 notitle, \
  'bench/results/beerpong-ladips-seed0/context_coverage.dat' index 46 using 1:2 with lines lt 2 lw 0.8 notitle, \
  'bench/results/beerpong-ladips-seed0/context_coverage.dat' index 47 using 1:2 with lines lt 3 lw 0.8 notitle, \
  'bench/results/beerpong-ladips-seed0/context_coverage.dat' index 48 using 1:2 with lines lt 4 lw 0.8 notitle, \
  'bench/results/beerpong-ladips-seed0/context_coverage.dat' index 49 using 1:2 with lines lt 5 lw 0.8 notitle, \
  'bench/results/beerpong-ladips-seed0/context_coverage.dat' index 50 using 1:2 with lines lt 6 lw 0.8 notitle, \
  'bench/results/beerpong-ladips-seed0/context_coverage.dat' index 51 using 1:2 with lines lt 7 lw 0.8 notitle, \
  'bench/results/beerpong-ladips-seed0/context_coverage.dat' index 52 using 1:2 with lines lt 8 lw 0.8 notitle, \
  'bench/results/beerpong-ladips-seed0/context_coverage.dat' index 53 using 1:2 with lines lt 9 lw 0.8 notitle, \
  'bench/results/beerpong-ladips-seed0/context_coverage.dat' index 54 using 1:2 with lines lt 1 lw 0.8 notitle, \
  'bench/results/beerpong-ladips-seed0/context_coverage.dat' index 55 using 1:2 with lines lt 2 lw 0.8 notitle, \
  'bench/results/beerpong-ladips-seed0/context_coverage.dat' index 56 using 1:2 with lines lt 3 lw 0.8 notitle, \
  'bench/results/beerpong-ladips-seed0/context_coverage.dat' index 57 using 1:2 with lines lt 4 lw 0.8 notitle, \
  'bench/results/beerpong-ladips-seed0/context_coverage.dat' index 58 using 1:2 with lines lt 5 lw 0.8 notitle, \
  'bench/results/beerpong-ladips-seed0/context_coverage.dat' index 59 using 1:2 with lines lt 6 lw 0.8 notitle, \
  'bench/results/beerpong-ladips-seed0/context_coverage.dat' index 60 using 1:2 with lines lt 7 lw 0.8 notitle, \
  'bench/results/beerpong-ladips-seed0/context_coverage.dat' index 61 using 1:2 with lines lt 8 lw 0.8 notitle, \
  'bench/results/beerpong-ladips-seed0/context_coverage.dat' index 62 using 1:2 with lines lt 9 lw 0.8 notitle, \
  'bench/results/beerpong-ladips-seed0/context_coverage.dat' index 63 using 1:2 with lines lt 1 lw 0.8 notitle, \
  'bench/results/beerpong-ladips-seed0/context_coverage.dat' index 64 using 1:2 with lines lt 2 lw 0.8 notitle, \
  'bench/results/beerpong-ladips-seed0/context_coverage.dat' index 65 using 1:2 with lines lt 3 lw 0.8 notitle, \
  'bench/results/beerpong-ladips-seed0/context_coverage.dat' index 66 using 1:2 with lines lt 4 lw 0.8 notitle, \
  'bench/results/beerpong-ladips-seed0/context_coverage.dat' index 67 using 1:2 with lines lt 5 lw 0.8 notitle, \
  'bench/results/beerpong-ladips-seed0/context_coverage.dat' index 68 using 1:2 with lines lt 6 lw 0.8 notitle, \
  'bench/results/beerpong-ladips-seed0/context_coverage.dat' index 69 using 1:2 with lines lt 7 lw 0.8 notitle, \
  'bench/results/beerpong-ladips-seed0/context_coverage.dat' index 70 using 1:2:(int($3) % 9 + 1) with points pt 7 ps 0.8 lc variable notitle
unset output
