# --objective and --error-floor: bad values are usage errors (exit 2, one
# line naming the option); the closure objective needs relations 1, 2 and 3;
# a refusal names the option and the data that would help.
set -e
F=$SF_FIXTURES/fit
expect2() { # pattern command...
    pat=$1; shift
    set +e; "$@" -o out.txt 2> err.txt; st=$?; set -e
    [ "$st" -eq 2 ] || { echo "expected exit 2, got $st: $*"; cat err.txt; exit 1; }
    grep -q -- "$pat" err.txt || { echo "no '$pat' in:"; cat err.txt; exit 1; }
    [ ! -e out.txt ] || { echo "out.txt written despite the error"; exit 1; }
}
expect2 "--objective: expected closure or relations, got 'best'" sf-fit --objective best "$F/exact-hom.tsv"
expect2 "--error-floor" sf-fit --error-floor -1 "$F/exact-hom.tsv"
expect2 "--objective closure: fits the law's three relations together; --fit must include 1, 2 and 3" \
    sf-fit --objective closure -f 1 "$F/exact-hom.tsv"
# without --objective a partial --fit falls back to the relations objective
sf-fit -q -f 1 "$F/exact-hom.tsv" -o rel.txt
grep -qx 'objective = relations' rel.txt
# no block with J <= J_switch: relation (2) (and the closure fit) say what to do
awk 'BEGIN { printf "# sf-table 1\n# kind homogeneous\n# columns\tphi\tJ\tJ_err\tmu\tmu_err\tTheta\tTheta_err\n";
    for (i = 0; i < 6; i++) { p = 0.5 + 0.02 * i; J = 0.1 * exp(-30 * (p - 0.5)); mu = 1 - p;
        printf "%g\t%.8g\t%.8g\t%.8g\t%.8g\t%.8g\t%.8g\n", p, J, 0.01 * J, mu, 0.01 * mu, 0.02 * J^0.7, 0.0002 * J^0.7 } }' > dilute.tsv
expect2 "relation (2) has 0 blocks with J <= J_switch = 0.001 (the smallest J is .*give --fix vartheta.*or add denser homogeneous data (phi above 0.6)" \
    sf-fit --objective relations -f 2 dilute.tsv
echo ok
