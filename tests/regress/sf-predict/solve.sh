# The paper's formulation (--formulation paper, its literal drag): sin at
# phi = 0.55, Ly = 100a (inside the window where the paper-literal model has a
# solution): converged, mass exact, symmetric, closure consistent.
set -e
sf-predict --formulation paper --drag literal --phi 0.55 --Ly 100 -o p.tsv
grep -q '^# status converged$' p.tsv
awk '/^# residual_norm/{if (!($3 < 1e-9)) {print "residual", $3; exit 1}}
     /^# mass_error/{m = $3 < 0 ? -$3 : $3; if (!(m < 1e-10)) {print "mass", $3; exit 1}}
     /^# n_gap_blocks/{if ($3 != 0) exit 1}' p.tsv
if grep -v '^#' p.tsv | grep -Eqi '(^|	)[-+]?(nan|inf)'; then exit 1; fi
awk -F'\t' 'FNR > 1 && !/^#/{n++; y[n]=$1; phi[n]=$2; J[n]=$3; mu[n]=$4; u[n]=$6; s[n]=$8; sum+=$2}
  END {
    if (n != 100) {print "rows", n; exit 1}
    if ((sum/n - 0.55)^2 > 1e-20) {print "mean", sum/n; exit 1}
    for (k = 1; k <= n; k++) {
      # even about y = 0 and about y = L/4; u odd about 0
      d1 = phi[k] - phi[n+1-k]; d2 = phi[k] - phi[(51-k) > 0 ? 51-k : 51-k+n]
      du = u[k] + u[n+1-k]
      if (d1*d1 > 1e-16 || d2*d2 > 1e-16 || du*du > 1e-14) {print "symmetry", k, d1, d2, du; exit 1}
      # relation (1) on every row
      g = 4.1*(0.6555-phi[k])^2; r = J[k]/mu[k]/g - 1
      if (r*r > 1e-20) {print "relation 1", k, r; exit 1}
      # sign of cos(2 pi y / L)
      c = cos(2*3.141592653589793*y[k]/100); if ((c > 0) != (s[k] > 0)) {print "sign", k; exit 1}
      if (phi[k] <= 0.47 || phi[k] >= 0.6104) {print "bounds", k; exit 1}
    }
  }' p.tsv
# same answer when the law comes from a file written in the sf-law format
cat > paper.law <<'LAW'
# sf-law 1
alpha = 4.1
phi_J = 0.6555
beta = 3
vartheta = 0.06
a = 1.44
b = 2.5
n1 = 2
n2 = 1.33
J_switch = 1e-3
epsilon = -10.98
phi_m = 0.618
zeta = 0.0004
lambda = 1.533
p = 0.8
q = 1.2
LAW
sf-predict --formulation paper --drag literal --law paper.law --phi 0.55 -o q.tsv
grep -v '^# \(history\|law \|law_source \)' p.tsv > a; grep -v '^# \(history\|law \|law_source \)' q.tsv > b
cmp a b
