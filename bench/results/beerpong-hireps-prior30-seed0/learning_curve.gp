# moeps picture script: `gnuplot bench/results/beerpong-hireps-prior30-seed0/learning_curve.gp` writes bench/results/beerpong-hireps-prior30-seed0/learning_curve.png and bench/results/beerpong-hireps-prior30-seed0/learning_curve.svg
set terminal pngcairo size 900,820 enhanced font 'DejaVu Sans,11' background rgb 'white'
set output 'bench/results/beerpong-hireps-prior30-seed0/learning_curve.png'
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
set datafile separator ','
set datafile missing ''
set multiplot layout 2,1 margins 0.09,0.91,0.07,0.94 spacing 0,0.12
set grid back lt 1 lc rgb '#dddddd' lw 1 dt 1
set key bottom right box opaque
set autoscale xfixmin
set autoscale xfixmax
set title 'whole model on 100 fixed test contexts (gating draw, component mean)'
set xlabel 'env_samples'
set ylabel 'test_reward'
set y2label 'test_success'
set y2range [0:1]
set y2tics
set ytics nomirror
plot 'bench/results/beerpong-hireps-prior30-seed0/metrics.csv' skip 1 using 2:16 axes x1y1 with linespoints lt 1 lw 2 pt 7 ps 0.5 title 'test_reward', \
     'bench/results/beerpong-hireps-prior30-seed0/metrics.csv' skip 1 using 2:17 axes x1y2 with linespoints lt 2 lw 2 pt 7 ps 0.5 title 'test_success'
set title 'the newest component''s fresh samples (training)'
set ylabel 'mean_reward'
set y2label 'success_rate'
plot 'bench/results/beerpong-hireps-prior30-seed0/metrics.csv' skip 1 using 2:3 axes x1y1 with lines lc rgb '#a0b8d8' lw 1 title 'mean_reward', \
     'bench/results/beerpong-hireps-prior30-seed0/metrics.csv' skip 1 using 2:4 axes x1y2 with lines lc rgb '#f3c9a0' lw 1 title 'success_rate'
unset multiplot
unset output
set terminal svg size 900,820 dynamic enhanced font 'DejaVu Sans,11' background rgb 'white'
set output 'bench/results/beerpong-hireps-prior30-seed0/learning_curve.svg'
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
set datafile separator ','
set datafile missing ''
set multiplot layout 2,1 margins 0.09,0.91,0.07,0.94 spacing 0,0.12
set grid back lt 1 lc rgb '#dddddd' lw 1 dt 1
set key bottom right box opaque
set autoscale xfixmin
set autoscale xfixmax
set title 'whole model on 100 fixed test contexts (gating draw, component mean)'
set xlabel 'env_samples'
set ylabel 'test_reward'
set y2label 'test_success'
set y2range [0:1]
set y2tics
set ytics nomirror
plot 'bench/results/beerpong-hireps-prior30-seed0/metrics.csv' skip 1 using 2:16 axes x1y1 with linespoints lt 1 lw 2 pt 7 ps 0.5 title 'test_reward', \
     'bench/results/beerpong-hireps-prior30-seed0/metrics.csv' skip 1 using 2:17 axes x1y2 with linespoints lt 2 lw 2 pt 7 ps 0.5 title 'test_success'
set title 'the newest component''s fresh samples (training)'
set ylabel 'mean_reward'
set y2label 'success_rate'
plot 'bench/results/beerpong-hireps-prior30-seed0/metrics.csv' skip 1 using 2:3 axes x1y1 with lines lc rgb '#a0b8d8' lw 1 title 'mean_reward', \
     'bench/results/beerpong-hireps-prior30-seed0/metrics.csv' skip 1 using 2:4 axes x1y2 with lines lc rgb '#f3c9a0' lw 1 title 'success_rate'
unset multiplot
unset output
