# moeps picture script: `gnuplot bench/results/beerpong-hireps-prior30-seed0/context_coverage.gp` writes bench/results/beerpong-hireps-prior30-seed0/context_coverage.png and bench/results/beerpong-hireps-prior30-seed0/context_coverage.svg
set terminal pngcairo size 902,900 enhanced font 'DejaVu Sans,11' background rgb 'white'
set output 'bench/results/beerpong-hireps-prior30-seed0/context_coverage.png'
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
set title "context coverage: 2σ ellipses of π(c|o)\n5 components, line width ∝ π(o)"
set xlabel 'context c1'
set ylabel 'context c2'
set size ratio -1
set grid back lt 1 lc rgb '#dddddd' lw 1 dt 1
set xrange [-0.4229059478:0.4470507146]
set yrange [-2.30552509:-1.07424286]
set object 1 rect from -0.32,-2.2 to 0.32,-1.2 behind fc rgb '#f2f2f2' fs solid 1.0 noborder
set object 2 rect from -0.32,-2.2 to 0.32,-1.2 front fs empty border lc rgb '#333333' lw 1.5 dt 2
set key outside right top box opaque
plot \
  'bench/results/beerpong-hireps-prior30-seed0/context_coverage.dat' index 0 using 1:2 with lines lt 1 lw 3.683439371 title 'o = 0 (π = 0.349)', \
  'bench/results/beerpong-hireps-prior30-seed0/context_coverage.dat' index 1 using 1:2 with lines lt 2 lw 2.420678384 title 'o = 1 (π = 0.196)', \
  'bench/results/beerpong-hireps-prior30-seed0/context_coverage.dat' index 2 using 1:2 with lines lt 3 lw 4 title 'o = 2 (π = 0.388)', \
  'bench/results/beerpong-hireps-prior30-seed0/context_coverage.dat' index 3 using 1:2 with lines lt 4 lw 0.9148854289 title 'o = 3 (π = 0.0139)', \
  'bench/results/beerpong-hireps-prior30-seed0/context_coverage.dat' index 4 using 1:2 with lines lt 5 lw 1.234619346 title 'o = 4 (π = 0.0527)', \
  'bench/results/beerpong-hireps-prior30-seed0/context_coverage.dat' index 5 using 1:2:(int($3) % 9 + 1) with points pt 7 ps 0.8 lc variable notitle
unset output
set terminal svg size 902,900 dynamic enhanced font 'DejaVu Sans,11' background rgb 'white'
set output 'bench/results/beerpong-hireps-prior30-seed0/context_coverage.svg'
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
set title "context coverage: 2σ ellipses of π(c|o)\n5 components, line width ∝ π(o)"
set xlabel 'context c1'
set ylabel 'context c2'
set size ratio -1
set grid back lt 1 lc rgb '#dddddd' lw 1 dt 1
set xrange [-0.4229059478:0.4470507146]
set yrange [-2.30552509:-1.07424286]
set object 1 rect from -0.32,-2.2 to 0.32,-1.2 behind fc rgb '#f2f2f2' fs solid 1.0 noborder
set object 2 rect from -0.32,-2.2 to 0.32,-1.2 front fs empty border lc rgb '#333333' lw 1.5 dt 2
set key outside right top box opaque
plot \
  'bench/results/beerpong-hireps-prior30-seed0/context_coverage.dat' index 0 using 1:2 with lines lt 1 lw 3.683439371 title 'o = 0 (π = 0.349)', \
  'bench/results/beerpong-hireps-prior30-seed0/context_coverage.dat' index 1 using 1:2 with lines lt 2 lw 2.420678384 title 'o = 1 (π = 0.196)', \
  'bench/results/beerpong-hireps-prior30-seed0/context_coverage.dat' index 2 using 1:2 with lines lt 3 lw 4 title 'o = 2 (π = 0.388)', \
  'bench/results/beerpong-hireps-prior30-seed0/context_coverage.dat' index 3 using 1:2 with lines lt 4 lw 0.9148854289 title 'o = 3 (π = 0.0139)', \
  'bench/results/beerpong-hireps-prior30-seed0/context_coverage.dat' index 4 using 1:2 with lines lt 5 lw 1.234619346 title 'o = 4 (π = 0.0527)', \
  'bench/results/beerpong-hireps-prior30-seed0/context_coverage.dat' index 5 using 1:2:(int($3) % 9 + 1) with points pt 7 ps 0.8 lc variable notitle
unset output
