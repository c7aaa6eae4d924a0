# The default (flow) formulation, end to end through the tool: sin, sin^3 and
# the two-harmonic forcing solve, admissibly and uniquely, with a regular
# Jacobian; the velocity closes over the period; quarter = full; today's
# symmetric solution is reproduced within the discretisation error; the grid
# converges; a forcing neither odd nor symmetric solves, its velocity offset
# set by the drag balance; bad forcing tables get a clear error.
set -e
finite() { if awk 'NR > 1 && !/^#/' "$1" | grep -Eqi '(^|	)[-+]?(nan|inf)'; then echo "$1: non-finite"; exit 1; fi; }
key() { awk -v k="$2" '$1 == "#" && $2 == k {print $3; exit}' "$1"; }
# the rows of two tables side by side (headers dropped): columns 1-10 and 11-20
rows() { awk 'NR > 1 && !/^#/' "$1"; }   # the data rows (the first line names the columns)
pair() { rows "$1" | cut -f1-10 > a.rows; rows "$2" | cut -f1-10 > b.rows; paste a.rows b.rows; }
for f in sin sin3 1:1,2:0.3; do
    sf-predict -q --forcing $f --phi 0.57 -o "p-$f.tsv"
    finite "p-$f.tsv"
    grep -q '^# status converged$' "p-$f.tsv"
    grep -q '^# admissible yes$' "p-$f.tsv"
    grep -q '^# solutions 1$' "p-$f.tsv"
    awk -v f=$f '$2 == "smallest_singular_value" {if (!($3 > 0.1)) {print f, "smallest singular value", $3; exit 1}}' "p-$f.tsv"
    # the velocity closes over the period: sum of sign J over the blocks (width 1)
    awk -F'\t' 'NR > 1 && !/^#/ {s += $8 * $3; a += $3} END {if (s*s > 1e-18 * a*a) {print "periodicity", s, a; exit 1}}' "p-$f.tsv"
    # relation (1) on every row outside the core (flags bit 8)
    awk -F'\t' 'NR > 1 && !/^#/ && int($10/8) % 2 == 0 {g = 4.1*(0.6555-$2)^2; r = $3/$4/g - 1; if (r*r > 1e-18) {print "relation 1", $1; exit 1}}' "p-$f.tsv"
done
# zero-stress points: the sign changes of du_inf/dy for sin and sin^3, the
# flow's own for the two-harmonic forcing (the shear cells of du_inf/dy are 36a
# and 64a wide; the stress cells are not)
[ "$(key p-sin.tsv zero_stress_y)" = 25 ] && grep -q '^# zero_stress_y 25 75$' p-sin3.tsv
z=$(key p-1:1,2:0.3.tsv zero_stress_y)
awk -v z=$z 'BEGIN {if (z < 17 || z > 21) {print "zero", z; exit 1}}'
# symmetric solutions of symmetric forcings, including the two cases the
# paper's formulation returned as zig-zags (the README's Ly 40 phi 0.56, sin^3 0.57)
sf-predict -q --Ly 40 --phi 0.56 -o readme.tsv
for t in readme.tsv p-sin3.tsv p-sin.tsv; do
    awk -F'\t' 'NR > 1 && !/^#/ {n++; phi[n] = $2} END {
      for (k = 1; k <= n; k++) { d1 = phi[k] - phi[n+1-k]; j = n/2 + 1 - k; if (j < 1) j += n; d2 = phi[k] - phi[j]
        if (d1*d1 > 1e-20 || d2*d2 > 1e-20) {print "symmetry", k, d1, d2; exit 1} } }' $t
done
# quarter = full
sf-predict -q --forcing sin3 --phi 0.57 --domain quarter -o q.tsv
pair q.tsv p-sin3.tsv | awk -F'\t' '{d = $2 - $12; if (d*d > 1e-24) {print "quarter", $1, d; exit 1}}'
# continuity with today: the paper's formulation's symmetric solution of
# sin^3 at 0.57 (same drag) within its discretisation error: rms dphi 3.5e-4
sf-predict -q --formulation paper --forcing sin3 --phi 0.57 -o old.tsv
pair old.tsv p-sin3.tsv | awk -F'\t' '{d = $2 - $12; s += d*d; n++} END {r = sqrt(s/n); if (!(r < 1e-3)) {print "rms", r; exit 1}}'
awk 'FNR == 1 {f++} $2 == "Lambda" {L[f] = $3} END {r = L[1]/L[2] - 1; if (r*r > 4e-6) {print "Lambda", L[1], L[2]; exit 1}}' old.tsv p-sin3.tsv
# grid refinement: Lambda converges (each halving of the width shrinks the change)
for w in 1 0.5 0.25 0.125; do sf-predict -q --phi 0.57 -w $w --starts 1 -o r$w.tsv; key r$w.tsv Lambda; done > lambda.txt
awk '{L[NR] = $1} END {d1 = L[1]-L[2]; d2 = L[2]-L[3]; d3 = L[3]-L[4]; d1 *= d1 < 0 ? -1 : 1; d2 *= d2 < 0 ? -1 : 1; d3 *= d3 < 0 ? -1 : 1
  if (!(d2 < d1/2 && d3 < d2/2)) {print "refinement", d1, d2, d3; exit 1}}' lambda.txt
# a forcing neither odd nor symmetric: the velocity offset comes from the drag
# balance (sum over blocks of phi (u_inf - u) = 0), not from u(0) = 0
sf-predict -q --forcing 1:1,2:0.3:45 --phi 0.57 --all-solutions all.tsv -o skew.tsv
grep -q '^# status converged$' skew.tsv && grep -q '^# admissible yes$' skew.tsv
grep -q '^# symmetry_defect nan$' skew.tsv
awk -F'\t' 'NR > 1 && !/^#/ {b += $2 * ($7 - $6); s += $2 * ($7 < 0 ? -$7 : $7)} END {if (!(b*b < 1e-4 * s*s)) {print "drag balance", b, s; exit 1}}' skew.tsv
awk -F'\t' 'NR > 1 && !/^#/ {u0 = $6; exit} END {if (u0*u0 < 1e-6) {print "u(0) pinned", u0; exit 1}}' skew.tsv
head -n 1 all.tsv | grep -q '^solution	y	phi'
[ "$(rows all.tsv | wc -l)" -eq 100 ]
# the same forcing as a table solves to the same profile (to the table's interpolation)
awk 'BEGIN {for (i = 0; i < 2000; i++) {y = i*0.05; printf "%.17g %.17g\n", y, sin(2*3.141592653589793*y/100) + 0.3*sin(4*3.141592653589793*y/100 + 3.141592653589793/4)}}' > skew.txt
sf-predict -q --forcing skew.txt --phi 0.57 --starts 1 -o skewt.tsv
pair skewt.tsv skew.tsv | awk -F'\t' '{d = $2 - $12; if (d*d > 1e-8) {print "table", $1, d; exit 1}}'
# bad forcing tables: one line each, exit 1 or 2, nothing written
bad() { # pattern file
    if sf-predict --forcing "$2" --phi 0.57 -o bad.tsv 2> err; then echo "$2 accepted"; exit 1; fi
    grep -q "$1" err || { echo "$2:"; cat err; exit 1; }
    test ! -e bad.tsv
}
printf '0 0\n25 1\n50 nan\n' > nan.txt;     bad 'nan.txt:3: u' nan.txt
printf '0 0\n25 1\n75\n' > gap.txt;         bad 'gap.txt:3: expected two columns' gap.txt
printf '0 0\n50 1\n100 0.5\n' > ends.txt;   bad 'ends are not periodic' ends.txt
printf '0 0\n60 1\n40 -1\n' > order.txt;    bad 'does not increase' order.txt
printf '0 0\n150 1\n' > out.txt;            bad 'outside the period' out.txt
bad 'expected sin, sin3, harmonics' cos
echo ok
