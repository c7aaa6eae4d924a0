# Hard cases: degenerate data exit 2 with a message; tables without errors
# fit with unit weights and say so; usage errors exit 2; missing columns and
# files exit 1; nothing is written on failure.
set -e
F=$SF_FIXTURES/fit
expect() { # status pattern command...
    want=$1 pat=$2; shift 2
    set +e; "$@" >out 2>err; rc=$?; set -e
    if [ "$rc" -ne "$want" ]; then echo "exit $rc, expected $want: $*"; cat err; exit 1; fi
    grep -q -- "$pat" err || { echo "no '$pat' in:"; cat err; exit 1; }
}
expect 2 "same phi = 0.58" sf-fit -o law.txt "$F/single-phi.tsv"
test ! -e law.txt
expect 2 "relation (3): 1 distinct phi" sf-fit --fit 3 "$F/single-phi.tsv"
# with phi_J held, one phi does determine alpha
sf-fit --fit 1 --fix phi_J -o one.txt "$F/single-phi.tsv"
grep -q '^alpha = 4.0999999' one.txt
# all four exponents of (2) free: scale-degenerate
expect 2 "cannot constrain" sf-fit --fit 2 --free a,b,n1,n2 "$F/noisy.tsv"
# no blocks below the switch
expect 2 "J <= J_switch" sf-fit --fit 2 --set J_switch=1e-6 "$F/noisy.tsv"
# homogeneous laws asked for without homogeneous data
expect 2 "no blocks from a homogeneous table" sf-fit --fit mu_power "$F/noisy.tsv"
# no _err columns: unit weights, covariance scaled, stated
sf-fit --fit 1 -o u.txt "$F/noerr.tsv" 2>err
grep -q "unit weights" err
grep -qx 'option.weights = unit' u.txt
grep -qx 'option.covariance = jacobian, scaled by chi2/dof' u.txt
# usage errors are all reported at once
# every problem at once, one line each, and nothing after them
expect 2 "^sf-fit: error: --fit: " sf-fit --fit 7 --free zz --bootstrap -1
test "$(grep -c '^sf-fit: error: ' err)" = 3 && test "$(wc -l < err)" = 3
expect 2 "not with --continuous" sf-fit --continuous --free J_switch "$F/noisy.tsv"
# runtime errors
expect 1 "not an sf table" sf-fit /dev/null
printf '# sf-table 1\n# columns\tphi\tJ\tmu\n0.5\t0.1\t1\n' > short.tsv
expect 1 "no column 'Theta'" sf-fit short.tsv
expect 1 "cannot open" sf-fit does-not-exist.tsv
# stdin
sf-fit --fit 1 < "$F/exact-hom.tsv" > s.txt
grep -q '^alpha = 4.09999' s.txt
