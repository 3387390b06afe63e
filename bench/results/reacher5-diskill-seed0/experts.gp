# moeps picture script: `gnuplot bench/results/reacher5-diskill-seed0/experts.gp` writes bench/results/reacher5-diskill-seed0/experts.png and bench/results/reacher5-diskill-seed0/experts.svg
set terminal pngcairo size 800,640 enhanced font 'DejaVu Sans,11' background rgb 'white'
set output 'bench/results/reacher5-diskill-seed0/experts.png'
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
set title 'test contexts coloured by the expert drawn from pi(o|c)'
set xlabel 'context 1'
set ylabel 'context 2'
set size ratio -1
set grid back lt 1 lc rgb '#e0e0e0' lw 1 dt 1
set key off
plot 'bench/results/reacher5-diskill-seed0/experts.dat' index 2 using 1:2:3:4:5:6 with boxxyerror fs empty lc rgb '#888888' dt 2 lw 1.5, \
     'bench/results/reacher5-diskill-seed0/experts.dat' index 0 using 1:2:(int($3) % 9 + 1) with points pt 7 ps 1.2 lc variable, \
     'bench/results/reacher5-diskill-seed0/experts.dat' index 1 using 1:2:(int($3) % 9 + 1) with points pt 2 ps 3 lw 3 lc variable
unset output
set terminal svg size 800,640 dynamic enhanced font 'DejaVu Sans,11' background rgb 'white'
set output 'bench/results/reacher5-diskill-seed0/experts.svg'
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
set title 'test contexts coloured by the expert drawn from pi(o|c)'
set xlabel 'context 1'
set ylabel 'context 2'
set size ratio -1
set grid back lt 1 lc rgb '#e0e0e0' lw 1 dt 1
set key off
plot 'bench/results/reacher5-diskill-seed0/experts.dat' index 2 using 1:2:3:4:5:6 with boxxyerror fs empty lc rgb '#888888' dt 2 lw 1.5, \
     'bench/results/reacher5-diskill-seed0/experts.dat' index 0 using 1:2:(int($3) % 9 + 1) with points pt 7 ps 1.2 lc variable, \
     'bench/results/reacher5-diskill-seed0/experts.dat' index 1 using 1:2:(int($3) % 9 + 1) with points pt 2 ps 3 lw 3 lc variable
unset output
