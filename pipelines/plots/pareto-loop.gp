# pipelines/plots/pareto-loop.gp — what accuracy costs, on what the loop
# delivers: for every variant of accuracy-loop.mk, the mean over the
# predicted flows of the rms phi error (left) and of the rms log10 J error
# (right) against the CPU time of the homogeneous runs the law rests on. The
# dashed lines are the loop's targets (rms phi 0.005, rms log10 J 0.1).
#   gnuplot -e "file='loop/accuracy-loop.tsv'; out='pareto.png'" pareto-loop.gp
if (!exists("file")) { print "pareto-loop.gp: set file='accuracy-loop.tsv'"; exit status 2 }
if (!exists("out")) { out = "pareto.png" }
W = 1200; H = 560
load system("dirname '" . ARG0 . "'") . "/common.gp"  # beside this script, whatever the working directory
ck = col(file, "knob"); cv = col(file, "value"); cc = col(file, "cpu_s")
cp = col(file, "phi_rms_mean"); cj = col(file, "log10_J_rms_mean")
knobs = "base realizations window integrator pump box phi_floor blocks"
sel(k, c) = (strcol(ck) eq k) ? column(c) : 1/0
set logscale x; set grid; set key outside right font ",8"
set xlabel "CPU time of the homogeneous runs [s]"
set multiplot layout 1,2 title "What accuracy costs in the loop: prediction error of the flows not fitted vs the CPU of the law's runs" font ",10"
do for [q in "phi J"] {
  c = (q eq "phi") ? cp : cj
  set ylabel (q eq "phi") ? "mean rms {/Symbol f} error" : "mean rms log_{10} J error"
  set yrange [0:*]
  tgt = (q eq "phi") ? 0.005 : 0.1
  plot for [i=1:words(knobs)] file u cc:(sel(word(knobs, i), c)) w p pt 7 ps 1.2 lc i t word(knobs, i), \
       for [i=1:words(knobs)] file u cc:(sel(word(knobs, i), c)):(strcol(cv)) w labels offset 0,0.8 font ",7" tc lt i notitle, \
       tgt w l dt 2 lc "black" t "target"
}
unset multiplot
