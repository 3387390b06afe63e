# moeps picture script: `gnuplot bench/results/report-beerpong-svsl-hireps30-ladips-reward/report.gp` writes bench/results/report-beerpong-svsl-hireps30-ladips-reward/report.png and bench/results/report-beerpong-svsl-hireps30-ladips-reward/report.svg
set terminal pngcairo size 900,560 enhanced font 'DejaVu Sans,11' background rgb 'white'
set output 'bench/results/report-beerpong-svsl-hireps30-ladips-reward/report.png'
reset
set encoding utf8
set termoption noenhanced
set title 'test_reward: interquartile mean over runs, 95 % stratified-bootstrap interval'
set xlabel 'environment samples'
set ylabel 'test_reward'
set grid back lt 1 lc rgb '#dddddd' lw 1 dt 1
set key bottom right box opaque
set xrange [0:3159984]
set format x '%.1s%c'
plot 'bench/results/report-beerpong-svsl-hireps30-ladips-reward/report.dat' index 0 using 1:3:4 with filledcurves fc rgb '#1f77b4' fs transparent solid 0.2 noborder notitle, \
     'bench/results/report-beerpong-svsl-hireps30-ladips-reward/report.dat' index 0 using 1:2 with lines lc rgb '#1f77b4' lw 2.5 title 'hireps (1 run)', \
     'bench/results/report-beerpong-svsl-hireps30-ladips-reward/report.dat' index 1 using 1:3:4 with filledcurves fc rgb '#d62728' fs transparent solid 0.2 noborder notitle, \
     'bench/results/report-beerpong-svsl-hireps30-ladips-reward/report.dat' index 1 using 1:2 with lines lc rgb '#d62728' lw 2.5 title 'ladips (1 run)', \
     'bench/results/report-beerpong-svsl-hireps30-ladips-reward/report.dat' index 2 using 1:3:4 with filledcurves fc rgb '#2ca02c' fs transparent solid 0.2 noborder notitle, \
     'bench/results/report-beerpong-svsl-hireps30-ladips-reward/report.dat' index 2 using 1:2 with lines lc rgb '#2ca02c' lw 2.5 title 'svsl (1 run)'
unset output
set terminal svg size 900,560 dynamic enhanced font 'DejaVu Sans,11' background rgb 'white'
set output 'bench/results/report-beerpong-svsl-hireps30-ladips-reward/report.svg'
reset
set encoding utf8
set termoption noenhanced
set title 'test_reward: interquartile mean over runs, 95 % stratified-bootstrap interval'
set xlabel 'environment samples'
set ylabel 'test_reward'
set grid back lt 1 lc rgb '#dddddd' lw 1 dt 1
set key bottom right box opaque
set xrange [0:3159984]
set format x '%.1s%c'
plot 'bench/results/report-beerpong-svsl-hireps30-ladips-reward/report.dat' index 0 using 1:3:4 with filledcurves fc rgb '#1f77b4' fs transparent solid 0.2 noborder notitle, \
     'bench/results/report-beerpong-svsl-hireps30-ladips-reward/report.dat' index 0 using 1:2 with lines lc rgb '#1f77b4' lw 2.5 title 'hireps (1 run)', \
     'bench/results/report-beerpong-svsl-hireps30-ladips-reward/report.dat' index 1 using 1:3:4 with filledcurves fc rgb '#d62728' fs transparent solid 0.2 noborder notitle, \
     'bench/results/report-beerpong-svsl-hireps30-ladips-reward/report.dat' index 1 using 1:2 with lines lc rgb '#d62728' lw 2.5 title 'ladips (1 run)', \
     'bench/results/report-beerpong-svsl-hireps30-ladips-reward/report.dat' index 2 using 1:3:4 with filledcurves fc rgb '#2ca02c' fs transparent solid 0.2 noborder notitle, \
     'bench/results/report-beerpong-svsl-hireps30-ladips-reward/report.dat' index 2 using 1:2 with lines lc rgb '#2ca02c' lw 2.5 title 'svsl (1 run)'
unset output
