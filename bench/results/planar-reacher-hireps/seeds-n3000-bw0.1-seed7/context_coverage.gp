# moeps picture script: `gnuplot bench/results/planar-reacher-hireps/seeds-n3000-bw0.1-seed7/context_coverage.gp` writes bench/results/planar-reacher-hireps/seeds-n3000-bw0.1-seed7/context_coverage.png and bench/results/planar-reacher-hireps/seeds-n3000-bw0.1-seed7/context_coverage.svg
set terminal pngcairo size 620,900 enhanced font 'DejaVu Sans,11' background rgb 'white'
set output 'bench/results/planar-reacher-hireps/seeds-n3000-bw0.1-seed7/context_coverage.png'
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
set title "context coverage: 2σ ellipses of π(c|o)\n9 components, line width ∝ π(o)"
set xlabel 'context c1'
set ylabel 'context c2'
set size ratio -1
set grid back lt 1 lc rgb '#dddddd' lw 1 dt 1
set xrange [3.576427012:8.480373386]
set yrange [-6.831555728:6.828867269]
set object 1 rect from 4.5,-6 to 7,6 behind fc rgb '#f2f2f2' fs solid 1.0 noborder
set object 2 rect from 4.5,-6 to 7,6 front fs empty border lc rgb '#333333' lw 1.5 dt 2
set key outside right top box opaque
plot \
  'bench/results/planar-reacher-hireps/seeds-n3000-bw0.1-seed7/context_coverage.dat' index 0 using 1:2 with lines lt 1 lw 2.245037053 title 'o = 0 (π = 0.088)', \
  'bench/results/planar-reacher-hireps/seeds-n3000-bw0.1-seed7/context_coverage.dat' index 1 using 1:2 with lines lt 2 lw 2.705009908 title 'o = 1 (π = 0.116)', \
  'bench/results/planar-reacher-hireps/seeds-n3000-bw0.1-seed7/context_coverage.dat' index 2 using 1:2 with lines lt 3 lw 1.328971762 title 'o = 2 (π = 0.0322)', \
  'bench/results/planar-reacher-hireps/seeds-n3000-bw0.1-seed7/context_coverage.dat' index 3 using 1:2 with lines lt 4 lw 2.689954165 title 'o = 3 (π = 0.115)', \
  'bench/results/planar-reacher-hireps/seeds-n3000-bw0.1-seed7/context_coverage.dat' index 4 using 1:2 with lines lt 5 lw 1.47205156 title 'o = 4 (π = 0.0409)', \
  'bench/results/planar-reacher-hireps/seeds-n3000-bw0.1-seed7/context_coverage.dat' index 5 using 1:2 with lines lt 6 lw 2.860761195 title 'o = 5 (π = 0.125)', \
  'bench/results/planar-reacher-hireps/seeds-n3000-bw0.1-seed7/context_coverage.dat' index 6 using 1:2 with lines lt 7 lw 2.614689414 title 'o = 6 (π = 0.11)', \
  'bench/results/planar-reacher-hireps/seeds-n3000-bw0.1-seed7/context_coverage.dat' index 7 using 1:2 with lines lt 8 lw 3.708874357 title 'o = 7 (π = 0.177)', \
  'bench/results/planar-reacher-hireps/seeds-n3000-bw0.1-seed7/context_coverage.dat' index 8 using 1:2 with lines lt 9 lw 4 title 'o = 8 (π = 0.195)', \
  'bench/results/planar-reacher-hireps/seeds-n3000-bw0.1-seed7/context_coverage.dat' index 9 using 1:2:(int($3) % 9 + 1) with points pt 7 ps 0.8 lc variable notitle
unset output
set terminal svg size 620,900 dynamic enhanced font 'DejaVu Sans,11' background rgb 'white'
set output 'bench/results/planar-reacher-hireps/seeds-n3000-bw0.1-seed7/context_coverage.svg'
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
set title "context coverage: 2σ ellipses of π(c|o)\n9 components, line width ∝ π(o)"
set xlabel 'context c1'
set ylabel 'context c2'
set size ratio -1
set grid back lt 1 lc rgb '#dddddd' lw 1 dt 1
set xrange [3.576427012:8.480373386]
set yrange [-6.831555728:6.828867269]
set object 1 rect from 4.5,-6 to 7,6 behind fc rgb '#f2f2f2' fs solid 1.0 noborder
set object 2 rect from 4.5,-6 to 7,6 front fs empty border lc rgb '#333333' lw 1.5 dt 2
set key outside right top box opaque
plot \
  'bench/results/planar-reacher-hireps/seeds-n3000-bw0.1-seed7/context_coverage.dat' index 0 using 1:2 with lines lt 1 lw 2.245037053 title 'o = 0 (π = 0.088)', \
  'bench/results/planar-reacher-hireps/seeds-n3000-bw0.1-seed7/context_coverage.dat' index 1 using 1:2 with lines lt 2 lw 2.705009908 title 'o = 1 (π = 0.116)', \
  'bench/results/planar-reacher-hireps/seeds-n3000-bw0.1-seed7/context_coverage.dat' index 2 using 1:2 with lines lt 3 lw 1.328971762 title 'o = 2 (π = 0.0322)', \
  'bench/results/planar-reacher-hireps/seeds-n3000-bw0.1-seed7/context_coverage.dat' index 3 using 1:2 with lines lt 4 lw 2.689954165 title 'o = 3 (π = 0.115)', \
  'bench/results/planar-reacher-hireps/seeds-n3000-bw0.1-seed7/context_coverage.dat' index 4 using 1:2 with lines lt 5 lw 1.47205156 title 'o = 4 (π = 0.0409)', \
  'bench/results/planar-reacher-hireps/seeds-n3000-bw0.1-seed7/context_coverage.dat' index 5 using 1:2 with lines lt 6 lw 2.860761195 title 'o = 5 (π = 0.125)', \
  'bench/results/planar-reacher-hireps/seeds-n3000-bw0.1-seed7/context_coverage.dat' index 6 using 1:2 with lines lt 7 lw 2.614689414 title 'o = 6 (π = 0.11)', \
  'bench/results/planar-reacher-hireps/seeds-n3000-bw0.1-seed7/context_coverage.dat' index 7 using 1:2 with lines lt 8 lw 3.708874357 title 'o = 7 (π = 0.177)', \
  'bench/results/planar-reacher-hireps/seeds-n3000-bw0.1-seed7/context_coverage.dat' index 8 using 1:2 with lines lt 9 lw 4 title 'o = 8 (π = 0.195)', \
  'bench/results/planar-reacher-hireps/seeds-n3000-bw0.1-seed7/context_coverage.dat' index 9 using 1:2:(int($3) % 9 + 1) with points pt 7 ps 0.8 lc variable notitle
unset output
