# pipelines/plots/fig3.gp — Fig. 3: predicted (lines, with the band
# from the law's uncertainties when present) against simulated (points with
# error bars) phi, J, mu and Theta for forcings not used in the fit.
#   gnuplot -e "sim='val1.tsv val2.tsv'; pred='pred1.tsv pred2.tsv'; out='fig3.png'" fig3.gp
# sim and pred are matched by position. With cmp='cmp1.tsv cmp2.tsv' (the
# block-by-block comparisons of sf-predict --comparison) the prediction is
# drawn on the simulation's blocks as it is compared: coarse-grained to them,
# J from block velocities as the simulation's, and its band the same way. The title says which law predicts
# (fitted here, or the paper's constants) and the key gives each case's
# errors against the simulation on its blocks (sf-predict --compare); note='...'
# adds a line under the title (e.g. why a target is missed).
if (!exists("sim") || !exists("pred")) { print "fig3.gp: set sim='...' and pred='...'"; exit status 2 }
if (!exists("out")) { out = "fig3.png" }
if (!exists("note")) { note = "" }
W = 1100; H = 860
load system("dirname '" . ARG0 . "'") . "/common.gp"  # beside this script, whatever the working directory

n = words(pred)
s0 = word(sim, 1); p0 = word(pred, 1)
sy = col(s0, "y"); py = col(p0, "y")
hasband = col(p0, "phi_lo") > 0
forcing = hdr(p0, "forcing")
fname = (forcing eq "sin3") ? "sin^3" : (forcing eq "sin") ? "sin" : (strstrt(forcing, ":") > 0 || forcing eq "harmonics") ? "harmonic (".forcing.")" : forcing
src = hdrline(p0, "law_source")
lawtext = (strstrt(src, "published") > 0) ? "the paper's published constants (not fitted here)" : \
          (strstrt(src, "not in this run") > 0) ? src : "fitted here from sf's own simulations (".src.")"
cform = hdrline(p0, "closure_form")
lawtext = lawtext . ((strstrt(cform, "homogeneous") == 1) ? "; closure: the homogeneous laws" : "; closure: relations (1)-(3)")
# each case: its mean phi and errors against its simulation (the compare_ header lines)
cmpv(f, key, field) = system(sprintf("awk '$1==\"#\" && $2==\"compare_%s\" {for (i = 3; i < NF; i++) if ($i == \"%s\") {print $(i+1); exit}}' '%s'", key, field, f))
label(i) = sprintf("{/Symbol f} = %.3f: rms {/Symbol Df} %s, rms {/Symbol D}log_{10}J %s, {/Symbol m} nrms %s", \
                   real(hdr(word(pred, i), "phi_mean")), cmpv(word(pred, i), "phi", "rms")[1:6], \
                   cmpv(word(pred, i), "log10_J", "rms")[1:5], cmpv(word(pred, i), "mu", "nrms")[1:5])
Ly = real(hdr(p0, "Ly"))

blev = hdr(p0, "band_level"); blev = (strlen(blev) > 0) ? real(blev) : 0.6827
bandtxt = sprintf("\nband: %.0f%%, %s", 100*blev, (strlen(hdrline(p0, "model_error")) > 0) ? "the law's constants and its discrepancy on the Kolmogorov flows" : "the law's constants")
title = sprintf("%s forcing, L_y = %g a: simulation (points, blocks of %s a) and prediction (lines%s)%s\nlaw: %s", \
                fname, Ly, hdr(p0, "compare_block_width"), exists("cmp") ? ", on the same blocks; J from block velocities" : "", \
                hasband ? bandtxt : "", lawtext)
if (strlen(note) > 0) { title = title . "\n" . note }
set multiplot layout 2,2 title title font ",10"
set grid; set key top right font ",7" spacing 0.9 opaque; set xlabel "y / a"; set xrange [0:Ly]
do for [q in "phi J mu Theta"] {
  set ylabel (q eq "phi" ? "{/Symbol f}" : q eq "mu" ? "{/Symbol m}" : q eq "Theta" ? "{/Symbol Q}" : "J")
  cs = col(s0, q); cse = col(s0, q."_err"); cp = col(p0, q)
  clo = col(p0, q."_lo"); chi = col(p0, q."_hi")
  # y range from the values (not the error bars, which can be huge for noisy blocks)
  lo = 1e300; hi = -1e300; set yrange [*:*]; unset logscale y
  do for [i=1:n] {
    if (exists("cmp")) { stats word(cmp, i) u col(word(cmp, 1), q."_pred") nooutput } else { stats word(pred, i) u cp nooutput }
    lo = (STATS_min < lo) ? STATS_min : lo; hi = (STATS_max > hi) ? STATS_max : hi
    stats word(sim, i) u cs nooutput; lo = (STATS_min < lo) ? STATS_min : lo; hi = (STATS_max > hi) ? STATS_max : hi
  }
  if (q eq "phi") { set format y "%g"; set ytics autofreq; set yrange [lo - 0.08*(hi-lo+1e-3):hi + 0.25*(hi-lo+1e-3)] } \
  else { lo = (lo > 0) ? lo : hi*1e-3; lo = lo/2; hi = hi*3; set logscale y; eval logtics("y", lo, hi); set yrange [lo:hi] }
  lt(i) = (q eq "phi") ? label(i) : sprintf("{/Symbol f} = %.3f", real(hdr(word(pred, i), "phi_mean")))
  if (exists("cmp")) {
    c0 = word(cmp, 1); cy = col(c0, "y"); cs2 = col(c0, q."_sim"); ce2 = col(c0, q."_sim_err")
    cp2 = col(c0, q."_pred"); cl2 = col(c0, q."_pred_lo"); ch2 = col(c0, q."_pred_hi")
    if (cl2 > 0) {
      plot for [i=1:n] word(cmp, i) u cy:cl2:ch2 w filledcurves fs transparent solid 0.25 lc i t "", \
           for [i=1:n] word(cmp, i) u cy:cp2 w lp lw 2 pt 6 ps 0.6 lc i t lt(i), \
           for [i=1:n] word(cmp, i) u cy:cs2:ce2 w yerrorbars pt 7 ps 0.5 lc i t ""
    } else {
      plot for [i=1:n] word(cmp, i) u cy:cp2 w lp lw 2 pt 6 ps 0.6 lc i t lt(i), \
           for [i=1:n] word(cmp, i) u cy:cs2:ce2 w yerrorbars pt 7 ps 0.5 lc i t ""
    }
  } else { if (hasband && clo > 0) {
    plot for [i=1:n] word(pred, i) u py:clo:chi w filledcurves fs transparent solid 0.25 lc i t "", \
         for [i=1:n] word(pred, i) u py:cp w l lw 2 lc i t lt(i), \
         for [i=1:n] word(sim, i) u sy:cs:cse w yerrorbars pt 7 ps 0.5 lc i t ""
  } else {
    plot for [i=1:n] word(pred, i) u py:cp w l lw 2 lc i t lt(i), \
         for [i=1:n] word(sim, i) u sy:cs:cse w yerrorbars pt 7 ps 0.5 lc i t ""
  } }
}
unset multiplot
