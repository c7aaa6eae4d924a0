# Accuracy against cost of the overdamped integrator (issue 7):
#   gnuplot -e "rows='rows.tsv'; out='RESULTS-overdamped.png'" tests/bench/overdamped-pareto.gp
# rows.tsv from overdamped_pareto.py (columns N phi setting steps cpu err err_pm).
if (!exists("rows")) rows = 'rows.tsv'
if (!exists("out")) out = 'RESULTS-overdamped.png'
set terminal pngcairo size 1150,560
set output out
set datafile separator "\t"
set logscale x
set xlabel 'CPU s per unit strain (1 thread)'
set ylabel 'max(|error of mu|, |error of P|) [%]'
set title "sf-run overdamped, St = 0.01, k = 1e4: paired errors against the converged reference\nVerlet at St = 0.01 costs 181-217 CPU s per strain at N = 800, 1176 at N = 3000 (same build)"
set key outside right top
set xrange [1:50]
set logscale y
set yrange [0.01:10]
set arrow from graph 0, first 2 to graph 1, first 2 nohead dt 2 lc rgb 'gray40'
set label "issue 7: 2%" at graph 0.85, first 2.08 tc rgb 'gray40'
heun(s) = strstrt(s, 'heun') == 1
plot for [p in "0.55 0.60 0.62 0.64"] rows skip 1 using ($2 == p+0 && $1 == 800 && heun(strcol(3)) ? $5 : 1/0):6:7 \
        with yerrorbars pt 7 ps 1.2 title 'heun, phi '.p, \
     for [p in "0.55 0.60 0.62 0.64"] rows skip 1 using ($2 == p+0 && $1 == 800 && !heun(strcol(3)) ? $5 : 1/0):6:7 \
        with yerrorbars pt 5 ps 1.2 title 'euler (0.005: the old default), phi '.p, \
     rows skip 1 using ($1 == 3000 ? $5 : 1/0):6:7 with yerrorbars pt 6 ps 1.6 lc rgb 'black' title 'N = 3000, phi 0.55', \
     rows skip 1 using ($1 == 800 && strcol(3) eq 'heun:0.08:1e-3:ic' ? $5 : 1/0):6 with points pt 4 ps 3 lc rgb 'red' title 'the default (heun 0.08)'
