# moeps picture script: `gnuplot bench/results/planar-reacher-hireps/seeds-n3000-bw0.1-seed7/postures.gp` writes bench/results/planar-reacher-hireps/seeds-n3000-bw0.1-seed7/postures.png and bench/results/planar-reacher-hireps/seeds-n3000-bw0.1-seed7/postures.svg
set terminal pngcairo size 1332,1040 enhanced font 'DejaVu Sans,11' background rgb 'white'
set output 'bench/results/planar-reacher-hireps/seeds-n3000-bw0.1-seed7/postures.png'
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
set size ratio -1
set grid back lt 1 lc rgb '#e0e0e0' lw 1 dt 1
set key off
set xlabel 'x'
set ylabel 'y'
set xrange [-0.6:7.237934255]
set yrange [-5.139067513:5.158081291]
set multiplot layout 2,3 title "planar reacher: postures per target (colour = component, green = tip, red dot = target)"
set title 'target (5.00, -4.50), 1 posture'
plot 'bench/results/planar-reacher-hireps/seeds-n3000-bw0.1-seed7/postures.dat' index 18 using 1:2:3:4:5:6 with boxxyerror fc rgb '#e8787a' fs solid 1.0 border lc rgb '#b22222', \
     'bench/results/planar-reacher-hireps/seeds-n3000-bw0.1-seed7/postures.dat' index 2 using 1:2 with points pt 7 ps 2.2 lc rgb '#d62728', \
     'bench/results/planar-reacher-hireps/seeds-n3000-bw0.1-seed7/postures.dat' index 0 using 1:2:(int($3) % 9 + 1) with linespoints lw 2 pt 7 ps 0.35 lc variable, \
     'bench/results/planar-reacher-hireps/seeds-n3000-bw0.1-seed7/postures.dat' index 1 using 1:2 with points pt 7 ps 1.0 lc rgb '#2ca02c'
set title 'target (6.50, -4.50), 1 posture'
plot 'bench/results/planar-reacher-hireps/seeds-n3000-bw0.1-seed7/postures.dat' index 18 using 1:2:3:4:5:6 with boxxyerror fc rgb '#e8787a' fs solid 1.0 border lc rgb '#b22222', \
     'bench/results/planar-reacher-hireps/seeds-n3000-bw0.1-seed7/postures.dat' index 5 using 1:2 with points pt 7 ps 2.2 lc rgb '#d62728', \
     'bench/results/planar-reacher-hireps/seeds-n3000-bw0.1-seed7/postures.dat' index 3 using 1:2:(int($3) % 9 + 1) with linespoints lw 2 pt 7 ps 0.35 lc variable, \
     'bench/results/planar-reacher-hireps/seeds-n3000-bw0.1-seed7/postures.dat' index 4 using 1:2 with points pt 7 ps 1.0 lc rgb '#2ca02c'
set title 'target (5.00, 0.00), 3 postures'
plot 'bench/results/planar-reacher-hireps/seeds-n3000-bw0.1-seed7/postures.dat' index 18 using 1:2:3:4:5:6 with boxxyerror fc rgb '#e8787a' fs solid 1.0 border lc rgb '#b22222', \
     'bench/results/planar-reacher-hireps/seeds-n3000-bw0.1-seed7/postures.dat' index 8 using 1:2 with points pt 7 ps 2.2 lc rgb '#d62728', \
     'bench/results/planar-reacher-hireps/seeds-n3000-bw0.1-seed7/postures.dat' index 6 using 1:2:(int($3) % 9 + 1) with linespoints lw 2 pt 7 ps 0.35 lc variable, \
     'bench/results/planar-reacher-hireps/seeds-n3000-bw0.1-seed7/postures.dat' index 7 using 1:2 with points pt 7 ps 1.0 lc rgb '#2ca02c'
set title 'target (6.50, 0.00), 2 postures'
plot 'bench/results/planar-reacher-hireps/seeds-n3000-bw0.1-seed7/postures.dat' index 18 using 1:2:3:4:5:6 with boxxyerror fc rgb '#e8787a' fs solid 1.0 border lc rgb '#b22222', \
     'bench/results/planar-reacher-hireps/seeds-n3000-bw0.1-seed7/postures.dat' index 11 using 1:2 with points pt 7 ps 2.2 lc rgb '#d62728', \
     'bench/results/planar-reacher-hireps/seeds-n3000-bw0.1-seed7/postures.dat' index 9 using 1:2:(int($3) % 9 + 1) with linespoints lw 2 pt 7 ps 0.35 lc variable, \
     'bench/results/planar-reacher-hireps/seeds-n3000-bw0.1-seed7/postures.dat' index 10 using 1:2 with points pt 7 ps 1.0 lc rgb '#2ca02c'
set title 'target (5.00, 4.50), 2 postures'
plot 'bench/results/planar-reacher-hireps/seeds-n3000-bw0.1-seed7/postures.dat' index 18 using 1:2:3:4:5:6 with boxxyerror fc rgb '#e8787a' fs solid 1.0 border lc rgb '#b22222', \
     'bench/results/planar-reacher-hireps/seeds-n3000-bw0.1-seed7/postures.dat' index 14 using 1:2 with points pt 7 ps 2.2 lc rgb '#d62728', \
     'bench/results/planar-reacher-hireps/seeds-n3000-bw0.1-seed7/postures.dat' index 12 using 1:2:(int($3) % 9 + 1) with linespoints lw 2 pt 7 ps 0.35 lc variable, \
     'bench/results/planar-reacher-hireps/seeds-n3000-bw0.1-seed7/postures.dat' index 13 using 1:2 with points pt 7 ps 1.0 lc rgb '#2ca02c'
set title 'target (6.50, 4.50), 2 postures'
plot 'bench/results/planar-reacher-hireps/seeds-n3000-bw0.1-seed7/postures.dat' index 18 using 1:2:3:4:5:6 with boxxyerror fc rgb '#e8787a' fs solid 1.0 border lc rgb '#b22222', \
     'bench/results/planar-reacher-hireps/seeds-n3000-bw0.1-seed7/postures.dat' index 17 using 1:2 with points pt 7 ps 2.2 lc rgb '#d62728', \
     'bench/results/planar-reacher-hireps/seeds-n3000-bw0.1-seed7/postures.dat' index 15 using 1:2:(int($3) % 9 + 1) with linespoints lw 2 pt 7 ps 0.35 lc variable, \
     'bench/results/planar-reacher-hireps/seeds-n3000-bw0.1-seed7/postures.dat' index 16 using 1:2 with points pt 7 ps 1.0 lc rgb '#2ca02c'
unset multiplot
unset output
set terminal svg size 1332,1040 dynamic enhanced font 'DejaVu Sans,11' background rgb 'white'
set output 'bench/results/planar-reacher-hireps/seeds-n3000-bw0.1-seed7/postures.svg'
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
set size ratio -1
set grid back lt 1 lc rgb '#e0e0e0' lw 1 dt 1
set key off
set xlabel 'x'
set ylabel 'y'
set xrange [-0.6:7.237934255]
set yrange [-5.139067513:5.158081291]
set multiplot layout 2,3 title "planar reacher: postures per target (colour = component, green = tip, red dot = target)"
set title 'target (5.00, -4.50), 1 posture'
plot 'bench/results/planar-reacher-hireps/seeds-n3000-bw0.1-seed7/postures.dat' index 18 using 1:2:3:4:5:6 with boxxyerror fc rgb '#e8787a' fs solid 1.0 border lc rgb '#b22222', \
     'bench/results/planar-reacher-hireps/seeds-n3000-bw0.1-seed7/postures.dat' index 2 using 1:2 with points pt 7 ps 2.2 lc rgb '#d62728', \
     'bench/results/planar-reacher-hireps/seeds-n3000-bw0.1-seed7/postures.dat' index 0 using 1:2:(int($3) % 9 + 1) with linespoints lw 2 pt 7 ps 0.35 lc variable, \
     'bench/results/planar-reacher-hireps/seeds-n3000-bw0.1-seed7/postures.dat' index 1 using 1:2 with points pt 7 ps 1.0 lc rgb '#2ca02c'
set title 'target (6.50, -4.50), 1 posture'
plot 'bench/results/planar-reacher-hireps/seeds-n3000-bw0.1-seed7/postures.dat' index 18 using 1:2:3:4:5:6 with boxxyerror fc rgb '#e8787a' fs solid 1.0 border lc rgb '#b22222', \
     'bench/results/planar-reacher-hireps/seeds-n3000-bw0.1-seed7/postures.dat' index 5 using 1:2 with points pt 7 ps 2.2 lc rgb '#d62728', \
     'bench/results/planar-reacher-hireps/seeds-n3000-bw0.1-seed7/postures.dat' index 3 using 1:2:(int($3) % 9 + 1) with linespoints lw 2 pt 7 ps 0.35 lc variable, \
     'bench/results/planar-reacher-hireps/seeds-n3000-bw0.1-seed7/postures.dat' index 4 using 1:2 with points pt 7 ps 1.0 lc rgb '#2ca02c'
set title 'target (5.00, 0.00), 3 postures'
plot 'bench/results/planar-reacher-hireps/seeds-n3000-bw0.1-seed7/postures.dat' index 18 using 1:2:3:4:5:6 with boxxyerror fc rgb '#e8787a' fs solid 1.0 border lc rgb '#b22222', \
     'bench/results/planar-reacher-hireps/seeds-n3000-bw0.1-seed7/postures.dat' index 8 using 1:2 with points pt 7 ps 2.2 lc rgb '#d62728', \
     'bench/results/planar-reacher-hireps/seeds-n3000-bw0.1-seed7/postures.dat' index 6 using 1:2:(int($3) % 9 + 1) with linespoints lw 2 pt 7 ps 0.35 lc variable, \
     'bench/results/planar-reacher-hireps/seeds-n3000-bw0.1-seed7/postures.dat' index 7 using 1:2 with points pt 7 ps 1.0 lc rgb '#2ca02c'
set title 'target (6.50, 0.00), 2 postures'
plot 'bench/results/planar-reacher-hireps/seeds-n3000-bw0.1-seed7/postures.dat' index 18 using 1:2:3:4:5:6 with boxxyerror fc rgb '#e8787a' fs solid 1.0 border lc rgb '#b22222', \
     'bench/results/planar-reacher-hireps/seeds-n3000-bw0.1-seed7/postures.dat' index 11 using 1:2 with points pt 7 ps 2.2 lc rgb '#d62728', \
     'bench/results/planar-reacher-hireps/seeds-n3000-bw0.1-seed7/postures.dat' index 9 using 1:2:(int($3) % 9 + 1) with linespoints lw 2 pt 7 ps 0.35 lc variable, \
     'bench/results/planar-reacher-hireps/seeds-n3000-bw0.1-seed7/postures.dat' index 10 using 1:2 with points pt 7 ps 1.0 lc rgb '#2ca02c'
set title 'target (5.00, 4.50), 2 postures'
plot 'bench/results/planar-reacher-hireps/seeds-n3000-bw0.1-seed7/postures.dat' index 18 using 1:2:3:4:5:6 with boxxyerror fc rgb '#e8787a' fs solid 1.0 border lc rgb '#b22222', \
     'bench/results/planar-reacher-hireps/seeds-n3000-bw0.1-seed7/postures.dat' index 14 using 1:2 with points pt 7 ps 2.2 lc rgb '#d62728', \
     'bench/results/planar-reacher-hireps/seeds-n3000-bw0.1-seed7/postures.dat' index 12 using 1:2:(int($3) % 9 + 1) with linespoints lw 2 pt 7 ps 0.35 lc variable, \
     'bench/results/planar-reacher-hireps/seeds-n3000-bw0.1-seed7/postures.dat' index 13 using 1:2 with points pt 7 ps 1.0 lc rgb '#2ca02c'
set title 'target (6.50, 4.50), 2 postures'
plot 'bench/results/planar-reacher-hireps/seeds-n3000-bw0.1-seed7/postures.dat' index 18 using 1:2:3:4:5:6 with boxxyerror fc rgb '#e8787a' fs solid 1.0 border lc rgb '#b22222', \
     'bench/results/planar-reacher-hireps/seeds-n3000-bw0.1-seed7/postures.dat' index 17 using 1:2 with points pt 7 ps 2.2 lc rgb '#d62728', \
     'bench/results/planar-reacher-hireps/seeds-n3000-bw0.1-seed7/postures.dat' index 15 using 1:2:(int($3) % 9 + 1) with linespoints lw 2 pt 7 ps 0.35 lc variable, \
     'bench/results/planar-reacher-hireps/seeds-n3000-bw0.1-seed7/postures.dat' index 16 using 1:2 with points pt 7 ps 1.0 lc rgb '#2ca02c'
unset multiplot
unset output
