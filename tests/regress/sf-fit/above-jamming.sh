# Relation (1) is fitted as sqrt(J/mu) = sqrt(alpha) (phi_J - phi), defined
# for every block: a block at or above a trial phi_J only adds residual. It
# neither pins phi_J just above itself (the old log-space fit did, and had to
# refuse) nor makes the fit fail; the closure is evaluated at its clamp there
# and its error stays finite and is reported.
set -e
row() { # phi J-factor: a block on relation (1) with 5% errors (J scaled by the factor)
    awk -v p=$1 -v f=$2 'BEGIN{mu=0.5; J=f*mu*4.1*(0.6555-p)^2; if (J <= 0) J = f;
        printf "%s\t0.001\t%.10g\t%.10g\t%.10g\t%.10g\t0.01\t0.001\t1\t0.01\n", p, J, 0.05*J, mu, 0.05*mu}'
}
{
    printf '# sf-table 1\n# kind homogeneous\n'
    printf '# columns\tphi\tphi_err\tJ\tJ_err\tmu\tmu_err\tTheta\tTheta_err\tP\tP_err\n'
    row 0.50 1; row 0.55 1.02; row 0.58 0.98; row 0.60 1.01; row 0.62 0.99; row 0.64 1
} > clean.tsv
# a block just above jamming (phi 0.66 +- 0.005, as a block near a layer
# gives), nearly arrested: J/mu = 4e-6
{ cat clean.tsv; printf '0.66\t0.005\t2e-6\t1e-7\t0.5\t0.025\t0.01\t0.001\t1\t0.01\n'; } > above.tsv
sf-fit -q --fit 1 clean.tsv -o clean.txt
sf-fit --fit 1 above.tsv -o above.txt 2> err.txt
# phi_J stays within 2 sigma of the clean fit, well below the dense block
awk -F' = ' 'FNR == NR && $1 == "phi_J" { split($2, c, " [+]- "); next }
    $1 == "phi_J" { split($2, a, " [+]- ") }
    $1 == "fit.1.chi2" && FNR != NR { chi2 = $2 }
    END { d = a[1] - c[1]; if (d < 0) d = -d;
          if (!(d < 2 * c[2]) || !(a[1] < 0.66 - 0.001)) { print "phi_J " a[1] " vs clean " c[1] " +- " c[2]; exit 1 } }' clean.txt above.txt
# the block only added residual
awk -F' = ' 'FNR == NR && $1 == "fit.1.chi2" { c = $2; next } $1 == "fit.1.chi2" { a = $2 }
    END { if (!(a > c)) { print "chi2 " a " not above " c; exit 1 } }' clean.txt above.txt
grep -qx 'fit.1.blocks = 7' above.txt
grep -qx 'fit.1.blocks_rhs_undefined = 1' above.txt
grep -qx 'fit.1.phi_max = 0.66000000000000003' above.txt
grep -q 'relation 1 (sqrt space, 7 blocks, phi 0.5-0.66)' err.txt
grep -q 'relation (1): 1 block at or above the fitted phi_J' err.txt
# the closure error is finite and counts the block at its clamp
grep -qx 'closure_error.clamped = 1' above.txt
awk -F' = ' '$1 ~ /^closure_error\.(rms|max)_log10_/ { if (!($2 + 0 > 0) || $2 == "-") { print; bad = 1 } } END { exit bad }' above.txt
# a block far above jamming (phi 0.9, as the layering of a small box gives) no longer makes the fit refuse
{ cat clean.tsv; printf '0.9\t0.001\t0.001\t0.0001\t0.5\t0.025\t0.01\t0.001\t1\t0.01\n'; } > far.tsv
sf-fit -q --fit 1 far.tsv -o far.txt
grep -qx 'fit.1.blocks = 7' far.txt
echo ok
