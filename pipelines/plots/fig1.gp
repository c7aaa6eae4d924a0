# pipelines/plots/fig1.gp — Fig. 1: profiles of one Kolmogorov run, with error bars:
# (a) u_x vs u_inf, (b) gamma_dot vs gamma_dot_inf, (c) delta_u, (d) phi, (e) P,
# (f) sigma_xy from the virial and from the integrated drag.
#   gnuplot -e "file='out/kol/L50-phi0.60.tsv'; out='fig1.png'" fig1.gp
if (!exists("file")) { print "fig1.gp: set file='profile.tsv'"; exit status 2 }
if (!exists("out")) { out = "fig1.png" }
W = 1200; H = 760
load system("dirname '" . ARG0 . "'") . "/common.gp"  # beside this script, whatever the working directory

flow = hdr(file, "flow"); kappa = real(hdr(file, "amplitude")); Ly = real(hdr(file, "Ly"))
phibar = real(hdr(file, "phi_mean")); nreal = hdr(file, "realizations"); nfr = hdr(file, "frames")
k = 2*pi/Ly
cy = col(file, "y")
c(n) = col(file, n)
# the imposed flow: sf-bin's u_inf and gamma_dot_inf columns (any flow), else the formulas
hasinf = c("u_inf") > 0
uinf(y) = (flow eq "sin3") ? kappa*sin(k*y)**3 : kappa*sin(k*y)
ginf(y) = (flow eq "sin3") ? 3*kappa*k*sin(k*y)**2*cos(k*y) : kappa*k*cos(k*y)
fname = (flow eq "sin3") ? "{/Symbol k} sin^3(2{/Symbol p}y/L_y)" : (flow eq "kolmogorov") ? "{/Symbol k} sin(2{/Symbol p}y/L_y)" : \
        (flow eq "harmonics") ? "{/Symbol k} {/Symbol S}_m A_m sin(2{/Symbol p}n_m y/L_y + P_m), modes ".hdrline(file, "modes") : flow
plural(n, w) = sprintf("%s %s%s", n, w, (n eq "1") ? "" : "s")
assign = hdr(file, "assign"); assign = (strlen(assign) > 0) ? assign : "centre"

set multiplot layout 2,3 title sprintf("u^{/Symbol \245} = %s, {/Symbol f} = %.3f, L_y = %g a, {/Symbol k} = %g\n%s, %s; blocks of %s a (%s assignment)", fname, phibar, Ly, kappa, plural(nreal, "realization"), plural(nfr, "frame"), hdr(file, "block_width"), assign) font ",10"
set xlabel "y / a"; set xrange [0:Ly]; set key top right font ",8"; set grid
set ylabel "u_x"
if (hasinf) {
  plot file u cy:c("ux"):c("ux_err") w yerrorbars pt 7 ps 0.5 t "u_x", file u cy:c("u_inf") w l lw 2 t "u^{/Symbol \245}"
} else {
  plot file u cy:c("ux"):c("ux_err") w yerrorbars pt 7 ps 0.5 t "u_x", uinf(x) w l lw 2 t "u^{/Symbol \245}"
}
set ylabel "d u_x / dy"
if (hasinf) {
  plot file u cy:c("gamma_dot"):c("gamma_dot_err") w yerrorbars pt 7 ps 0.5 t "{/Symbol g}\307", file u cy:c("gamma_dot_inf") w l lw 2 t "{/Symbol g}\307^{/Symbol \245}"
} else {
  plot file u cy:c("gamma_dot"):c("gamma_dot_err") w yerrorbars pt 7 ps 0.5 t "{/Symbol g}\307", ginf(x) w l lw 2 t "{/Symbol g}\307^{/Symbol \245}"
}
set ylabel "{/Symbol d}u"
plot file u cy:c("delta_u"):c("delta_u_err") w yerrorbars pt 7 ps 0.5 t "{/Symbol d}u"
set ylabel "{/Symbol f}"
plot file u cy:c("phi"):c("phi_err") w yerrorbars pt 7 ps 0.5 t "{/Symbol f}", phibar w l dt 2 t "mean"
set ylabel "P"
plot file u cy:c("P"):c("P_err") w yerrorbars pt 7 ps 0.5 t "P"
set ylabel "{/Symbol s}_{xy}"
plot file u cy:c("sigma_xy"):c("sigma_xy_err") w yerrorbars pt 7 ps 0.5 t "virial", \
     file u cy:c("sigma_xy_drag"):c("sigma_xy_drag_err") w yerrorbars pt 6 ps 0.6 t "integrated drag"
unset multiplot
