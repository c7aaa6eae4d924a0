# Relation (1) needs phi < phi_J in every block. When one block sits far
# above jamming (here phi = 0.9, as the particle layering of a small box can
# give), the least-squares phi_J ends pinned just above it; sf-fit must refuse
# (exit 2, naming phi_J and the block) rather than report it with sigma ~ 1e-16.
set -e
{
    printf '# sf-table 1\n# kind homogeneous\n'
    printf '# columns\tphi\tphi_err\tJ\tJ_err\tmu\tmu_err\tTheta\tTheta_err\tP\tP_err\n'
    for phi in 0.50 0.55 0.58 0.60 0.62; do
        awk -v p=$phi 'BEGIN{mu=0.5; J=mu*4.1*(0.6555-p)^2; printf "%s\t0.001\t%.10g\t%.10g\t%.10g\t%.10g\t0.01\t0.001\t1\t0.01\n", p, J, 0.05*J, mu, 0.05*mu}'
    done
    printf '0.9\t0.001\t0.001\t0.0001\t0.5\t0.025\t0.01\t0.001\t1\t0.01\n'
} > pinned.tsv
set +e
sf-fit --fit 1 pinned.tsv -o law.txt 2> err.txt
status=$?
set -e
[ "$status" -eq 2 ] || { echo "expected exit 2, got $status"; cat err.txt; exit 1; }
grep -q "relation (1): phi_J = .* is pinned just above the densest block (phi = 0.9" err.txt
[ ! -e law.txt ] || { echo "law.txt written despite the error"; exit 1; }
# without the 0.9 block the same data fit alpha = 4.1, phi_J = 0.6555
head -n -1 pinned.tsv > clean.tsv
sf-fit -q --fit 1 clean.tsv -o law.txt
awk '$1 == "phi_J" { d = $3 - 0.6555; if (d < 0) d = -d; exit !(d < 1e-6) }' law.txt
echo ok
