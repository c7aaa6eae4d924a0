# pipelines/plots/fig3.gp — Fig. 3: predicted (line, with the band from the law's
# uncertainties when present) vs simulated (points) phi, J, mu, Theta for sin^3.
#   gnuplot -e "sim='val1.tsv val2.tsv'; pred='pred1.tsv pred2.tsv'; out='fig3.png'" fig3.gp
# sim and pred are matched by position in the two lists.
if (!exists("sim") || !exists("pred")) { print "fig3.gp: set sim='...' and pred='...'"; exit status 2 }
if (!exists("out")) { out = "fig3.png" }
W = 1000; H = 800
load system("dirname '" . ARG0 . "'") . "/common.gp"  # beside this script, whatever the working directory

n = words(pred)
s0 = word(sim, 1); p0 = word(pred, 1)
sy = col(s0, "y"); py = col(p0, "y")
hasband = col(p0, "phi_lo") > 0
label(i) = sprintf("{/Symbol f} = %.3f", real(hdr(word(pred, i), "phi_mean")))
Ly = real(hdr(p0, "Ly"))

set multiplot layout 2,2 title sprintf("sin^3 forcing, L_y = %g a: simulation (points) and prediction (lines%s)", Ly, hasband ? ", band" : "")
set grid; set key top right font ",8"; set xlabel "y / a"; set xrange [0:Ly]
do for [q in "phi J mu Theta"] {
  set ylabel (q eq "phi" ? "{/Symbol f}" : q eq "mu" ? "{/Symbol m}" : q eq "Theta" ? "{/Symbol Q}" : "J")
  cs = col(s0, q); cse = col(s0, q."_err"); cp = col(p0, q)
  clo = col(p0, q."_lo"); chi = col(p0, q."_hi")
  # y range from the values (not the error bars, which can be huge for noisy blocks)
  lo = 1e300; hi = -1e300; set yrange [*:*]; unset logscale y
  do for [i=1:n] {
    stats word(pred, i) u cp nooutput; lo = (STATS_min < lo) ? STATS_min : lo; hi = (STATS_max > hi) ? STATS_max : hi
    stats word(sim, i) u cs nooutput; lo = (STATS_min < lo) ? STATS_min : lo; hi = (STATS_max > hi) ? STATS_max : hi
  }
  if (q eq "phi") { set format y "%g" } else { set logscale y; set format y "10^{%L}" }
  if (q eq "phi") { set yrange [lo - 0.05*(hi-lo+1e-3):hi + 0.05*(hi-lo+1e-3)] } else { lo = (lo > 0) ? lo : hi*1e-3; set yrange [lo/2:hi*2] }
  if (hasband && clo > 0) {
    plot for [i=1:n] word(pred, i) u py:clo:chi w filledcurves fs transparent solid 0.25 lc i t "", \
         for [i=1:n] word(pred, i) u py:cp w l lw 2 lc i t label(i), \
         for [i=1:n] word(sim, i) u sy:cs:cse w yerrorbars pt 7 ps 0.5 lc i t ""
  } else {
    plot for [i=1:n] word(pred, i) u py:cp w l lw 2 lc i t label(i), \
         for [i=1:n] word(sim, i) u sy:cs:cse w yerrorbars pt 7 ps 0.5 lc i t ""
  }
}
unset multiplot
