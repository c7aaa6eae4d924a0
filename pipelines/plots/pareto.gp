# pipelines/plots/pareto.gp — the accuracy study: error against CPU time, one
# panel per flow (shear: max relative error of mu, J, Theta; Kolmogorov:
# max(rms phi error / phi_mean, relative P error)). Each point is one knob
# value (label); the reference of each knob (ref = yes, error 0) is not drawn.
# The dashed line is the noise floor: errors below it are not resolved.
#   gnuplot -e "file='out/accuracy/accuracy.tsv'; out='pareto.png'" pareto.gp
if (!exists("file")) { print "pareto.gp: set file='accuracy.tsv'"; exit status 2 }
if (!exists("out")) { out = "pareto.png" }
W = 1200; H = 560
load system("dirname '" . ARG0 . "'") . "/common.gp"  # beside this script, whatever the working directory
cf = col(file, "flow"); ck = col(file, "knob"); cv = col(file, "value"); cr = col(file, "ref")
cc = col(file, "cpu"); ce = col(file, "err_max"); cres = col(file, "resolved")
cnm = col(file, "noise_mu"); cnp = col(file, "noise_P")
knobs = "dt st k hc box integrator frames real width"
short(s) = (strstrt(s, "overdamped") ? "od" : strstrt(s, "verlet") ? "verlet" : s)
# errors below 1e-4 (e.g. re-binning phi, exact by mass conservation) are drawn at the floor
sel(f, k) = (strcol(cf) eq f && strcol(ck) eq k && strcol(cr) ne "yes") ? (column(ce) < 1e-4 ? 1e-4 : column(ce)) : 1/0
set logscale xy; set format y "10^{%L}"; set grid
set xlabel "CPU time of the runs [s]"; set key outside right font ",8"
set multiplot layout 1,2 title "What accuracy costs: error against the knob's reference vs CPU time (open: not resolved from noise)"
do for [fl in "shear kol"] {
  set title (fl eq "shear" ? "simple shear: max rel. error of {/Symbol m}, J, {/Symbol Q}" : "Kolmogorov: max(rms {/Symbol f} err/{/Symbol f}, rel. P err)")
  set ylabel "error"
  set yrange [5e-5:*]
  plot for [i=1:words(knobs)] NaN w p pt 7 ps 1.2 lc i t word(knobs, i), \
       for [i=1:words(knobs)] file u cc:(sel(fl, word(knobs, i))):(strcol(cres) eq "yes" ? 7 : 6) w p pt var ps 1.2 lc i notitle, \
       for [i=1:words(knobs)] file u cc:(sel(fl, word(knobs, i))):(short(strcol(cv))) w labels offset 0,0.8 font ",7" tc lt i notitle
}
unset multiplot
