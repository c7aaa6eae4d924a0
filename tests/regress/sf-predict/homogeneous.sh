# --closure-form homogeneous: the local state from the law file's homogeneous
# laws (sf-fit --fit hom: phi = phi_J - c J^x, mu = mu_J + c J^x, Theta = c J^x),
# here the values sf-fit gives on sf's own 20^3 homogeneous runs (2026-12-15):
# a sin flow at mean phi 0.60 solves, admissibly, its closure recorded; bands
# sample the laws' covariance; a law without the homogeneous laws is refused
# with the fit to run; the paper formulation refuses the option.
set -e
sf-fit --law paper > law.txt
cat >> law.txt <<'LAW'
phi_power.phi_J = 0.65655376
phi_power.phi_J.sigma = 0.0004
phi_power.c = 0.372212
phi_power.c.sigma = 0.004
phi_power.x = 0.376756
phi_power.x.sigma = 0.005
mu_J.mu_J = 0.1146804
mu_J.mu_J.sigma = 0.003
mu_J.c = 2.663929
mu_J.c.sigma = 0.02
mu_J.x = 0.401273
mu_J.x.sigma = 0.004
Theta_power.c = 0.2801592
Theta_power.c.sigma = 0.002
Theta_power.x = 0.7452566
Theta_power.x.sigma = 0.002
LAW
sf-predict -q --law law.txt --closure-form homogeneous --phi 0.60 --bands 8 -o h.tsv
grep -q '^# status converged$' h.tsv && grep -q '^# admissible yes$' h.tsv
grep -q '^# closure_form homogeneous (phi = 0.65655376 - 0.372212 J^0.376756, mu = 0.1146804' h.tsv
grep -q '^# bands_solved 8$' h.tsv
# the branch reaches phi_J - 1e-4 (mu falls monotonically to mu_J)
awk '$2 == "phi_hi" {d = $3 - 0.65645376; if (d*d > 1e-20) exit 1; n = 1} END {if (!n) exit 1}' h.tsv
# relation (1) is not what sets J here: J follows phi = phi_J - c J^x on every non-core row
awk -F'\t' 'NR > 1 && !/^#/ && int($10/8) % 2 == 0 {p = 0.65655376 - 0.372212 * $3^0.376756; d = p - $2; if (d*d > 1e-20) {print $1, d; exit 1}}' h.tsv
sf-fit --law paper > plain.txt
if sf-predict -q --law plain.txt --closure-form homogeneous --phi 0.60 -o x.tsv 2> err; then exit 1; fi
grep -q "no homogeneous law 'phi_power.phi_J' (fit them: sf-fit --fit hom" err && test ! -e x.tsv
if sf-predict --formulation paper --closure-form homogeneous -o x.tsv 2> err; then exit 1; fi
grep -q 'closure-form homogeneous: only with --formulation flow' err
echo ok
