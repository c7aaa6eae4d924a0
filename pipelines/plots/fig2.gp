# pipelines/plots/fig2.gp — Fig. 2: (a) phi(J), (b) mu(J), (c) Theta(J) for the
# homogeneous (black triangles) and inhomogeneous blocks, and the three collapses
# (d) J/mu vs phi, (e) Theta^a mu^b vs J, (f) J/(Theta^p mu^q) vs phi, with the law.
#   gnuplot -e "hom='h1.tsv h2.tsv'; inh='k1.tsv k2.tsv'; collapse='collapse.tsv'; law='law.txt'; out='fig2.png'" fig2.gp
if (!exists("hom")) { hom = "" }
if (!exists("inh")) { inh = "" }
if (!exists("collapse") || !exists("law")) { print "fig2.gp: set collapse='collapse.tsv' and law='law.txt'"; exit status 2 }
if (!exists("out")) { out = "fig2.png" }
W = 1200; H = 760
load system("dirname '" . ARG0 . "'") . "/common.gp"  # beside this script, whatever the working directory

f0 = (words(hom) > 0) ? word(hom, 1) : word(inh, 1)
cJ = col(f0, "J"); cphi = col(f0, "phi"); cmu = col(f0, "mu"); cT = col(f0, "Theta")
alpha = lawv(law, "alpha"); phiJ = lawv(law, "phi_J"); beta = lawv(law, "beta"); vth = lawv(law, "vartheta")
n1 = lawv(law, "n1"); n2 = lawv(law, "n2"); Js = lawv(law, "J_switch")
eps = lawv(law, "epsilon"); phim = lawv(law, "phi_m"); zeta = lawv(law, "zeta"); lam = lawv(law, "lambda")
rel1(p) = (p < phiJ) ? alpha*(phiJ - p)**2 : 1/0
rel2(J) = (J > Js) ? beta*J**n1 : vth*J**n2
F2(p) = eps*((p - phim) + sqrt((p - phim)**2 + zeta)) + lam*p
label(f) = sprintf("L=%s {/Symbol f}=%.2f", hdr(f, "Ly"), real(hdr(f, "phi_mean")))
# one colour per inhomogeneous case, the same in both rows: neither black (the
# homogeneous points) nor red (the law)
pal = "#9400d3 #009e73 #56b4e9 #e69f00 #0072b2 #cc79a7 #8b4513 #808000 #00ced1 #ff69b4 #4b0082 #b8860b"
kc(k) = (k < 1) ? "black" : word(pal, int(k - 1) % words(pal) + 1)

src = system(sprintf("awk '$1==\"source\" && $2==\"=\" {sub(/^source = /, \"\"); print; exit}' '%s'", law))
used = system(sprintf("awk '$1==\"blocks.used\" {print $3; exit}' '%s'", law))
lawtext = (strstrt(src, "published") > 0) ? "the paper's published law (not fitted here)" : \
          (strstrt(src, "not in this run") > 0) ? src : \
          (strlen(used) > 0) ? sprintf("the law fitted here (sf-fit, %s blocks)", used) : "the law of ".law
set multiplot layout 2,3 title "Homogeneous (black) and inhomogeneous blocks; collapses with ".lawtext." (red line)" font ",10"
set grid; set key bottom right font ",7" spacing 0.8
set logscale x; set format x "10^{%L}"; set xlabel "J"
# the homogeneous clause only when there are homogeneous tables (gnuplot's
# plot-for over an empty range still opens a file named " ")
homclause(c) = (words(hom) > 0) ? sprintf("for [i=1:words(hom)] word(hom, i) u cJ:%s w p pt 9 lc 'black' ps 0.7 t '', ", c) : ""
set ylabel "{/Symbol f}"
eval "plot ".homclause("cphi")."for [i=1:words(inh)] word(inh, i) u cJ:cphi w p pt 7 ps 0.4 lc rgb kc(i) t label(word(inh, i))"
set ylabel "{/Symbol m}"; set logscale y; set format y "10^{%L}"
eval "plot ".homclause("cmu")."for [i=1:words(inh)] word(inh, i) u cJ:cmu w p pt 7 ps 0.4 lc rgb kc(i) t ''"
set ylabel "{/Symbol Q}"
eval "plot ".homclause("cT")."for [i=1:words(inh)] word(inh, i) u cJ:cT w p pt 7 ps 0.4 lc rgb kc(i) t ''"

ch = col(collapse, "homogeneous"); cp = col(collapse, "phi"); cj = col(collapse, "J"); cg = col(collapse, "group")
cgp = col(collapse, "group_phi_mean"); cgl = col(collapse, "group_Ly")
l1 = col(collapse, "lhs1"); l2 = col(collapse, "lhs2"); l3 = col(collapse, "lhs3")
# one colour per inhomogeneous group (the homogeneous ones are black), and a
# legend entry only for what is drawn
stats collapse u (column(ch) == 1 ? 1 : 0) nooutput; nhom = STATS_sum
stats collapse u cg nooutput; ngroups = int(STATS_max)
# sf-fit numbers the groups in the order of its tables, homogeneous first (as
# the pipelines give them), so inhomogeneous group g is case g - nhomg of the top row
stats collapse u (column(ch) == 1 ? column(cg) : 0) nooutput; nhomg = int(STATS_max)
ghom(g) = real(system(sprintf("awk -F'\t' 'NR > 1 && !/^#/ && $%d == %d {print $%d; exit}' '%s'", cg, g, ch, collapse)))
glabel(g) = system(sprintf("awk -F'\t' 'NR > 1 && !/^#/ && $%d == %d {printf \"L=%%s {/Symbol f}=%%.2f\", $%d, $%d; exit}' '%s'", cg, g, cgl, cgp, collapse))
homplot(x, c) = (nhom > 0) ? sprintf("collapse u %s:(column(ch) == 1 ? column(%d) : 1/0) w p pt 9 lc 'black' ps 0.7 t 'homogeneous', ", x, c) : ""
inhplot(x, c, keyed) = sprintf("for [g=1:ngroups] collapse u %s:(column(cg) == g && column(ch) == 0 ? column(%d) : 1/0) w p pt 7 lc rgb kc(g - nhomg) ps 0.4 t (%d && ghom(g) == 0 ? glabel(g) : ''), ", x, c, keyed)
set key bottom left
unset logscale x; set format x "%g"; set xlabel "{/Symbol f}"; set xrange [0.4:0.68]
set ylabel "J/{/Symbol m}"
eval "plot ".homplot("cp", l1).inhplot("cp", l1, 1)."rel1(x) w l lw 2 lc 'red' t sprintf('%.3g ({/Symbol f}_J - {/Symbol f})^2, {/Symbol f}_J = %.4f', alpha, phiJ)"
set xrange [*:*]; set logscale x; set format x "10^{%L}"; set xlabel "J"
set ylabel "{/Symbol Q}^a {/Symbol m}^b"
eval "plot ".homplot("cj", l2).inhplot("cj", l2, 0)."rel2(x) w l lw 2 lc 'red' t 'relation (2)'"
unset logscale x; set format x "%g"; set xlabel "{/Symbol f}"; set xrange [0.4:0.68]
unset logscale y; set format y "%g"
set ylabel "J / ({/Symbol Q}^p {/Symbol m}^q)"
eval "plot ".homplot("cp", l3).inhplot("cp", l3, 0)."F2(x) w l lw 2 lc 'red' t 'F_2({/Symbol f})'"
unset multiplot
