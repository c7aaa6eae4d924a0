# Blocks exactly on the paper's law (SPEC §5.2 closed form; homogeneous and
# inhomogeneous tables) give back the constants to 1e-6; the six bad blocks
# (undefined, J <= 0, mu <= 0, Theta <= 0, P <= 0, low shear) are excluded and
# counted; the collapse table has lhs = rhs on every block.
set -e
F=$SF_FIXTURES/fit
sf-fit --fit 1,2,3 --objective relations -o law.txt -c collapse.tsv "$F/exact-hom.tsv" "$F/exact-inhom.tsv" 2>err
awk -F' = ' '
    BEGIN { v["alpha"]=4.1; v["phi_J"]=0.6555; v["beta"]=3; v["vartheta"]=0.06;
            v["epsilon"]=-10.98; v["phi_m"]=0.618; v["zeta"]=0.0004; v["lambda"]=1.533 }
    ($1 in v) { split($2, x, " [+]- "); d = (x[1] - v[$1]) / v[$1]; if (d < 0) d = -d;
                if (d > 1e-6 || !(x[2] > 0)) { print "bad " $0; bad = 1 }; n++ }
    END { if (n != 8) { print "expected 8 fitted parameters, got " n; exit 1 } exit bad }' law.txt
grep -qx 'blocks.used = 49' law.txt
grep -qx 'blocks.excluded = 6' law.txt
for k in undefined J_nonpositive mu_nonpositive Theta_nonpositive P_nonpositive low_shear; do
    grep -qx "excluded.$k = 1" law.txt
done
grep -q '6 of 55 blocks excluded' err
grep -qx 'fit.1.space = sqrt' law.txt
grep -qx 'fit.1.phi_min = 0.47999999999999998' law.txt
grep -qx 'objective = relations' law.txt
grep -qx 'fit.3.free = epsilon,phi_m,zeta,lambda' law.txt
grep -q '^collapse.1.group.2 = ' law.txt
grep -q '^correlation.3.epsilon.phi_m = ' law.txt
# collapse: one row per used block, both sides equal
test "$(tail -n +2 collapse.tsv | grep -vc '^#')" -eq 49
awk -F'\t' 'FNR == 1 { for (i = 1; i <= NF; i++) c[$i] = i; next } /^#/ { next }
    { for (r = 1; r <= 3; r++) { l = $c["lhs" r]; h = $c["rhs" r]; d = (l - h) / h; if (d < 0) d = -d;
          if (d > 1e-9) { print "row " NR " relation " r ": " l " vs " h; bad = 1 } } }
    END { exit bad }' collapse.tsv
grep -q '^# group 2 file .*exact-inhom.tsv kind inhomogeneous flow kolmogorov phi_mean 0.57999999999999996 Ly 50 blocks 23$' collapse.tsv
# no NaN anywhere
! grep -qi 'nan' law.txt collapse.tsv
# per-group collapse: an exact group beside a noisy one (5% errors) shows the
# difference; --use homogeneous fits (1)-(3) to the exact group alone
sf-fit --fit 1 -o mixed.txt "$F/exact-hom.tsv" "$F/noisy.tsv" 2>/dev/null
awk -F' = ' '$1 == "collapse.1.group.1" { a = $2 } $1 == "collapse.1.group.2" { b = $2 }
    END { if (!(b > 0.02 && a < 0.1 * b)) { print "group scores " a " " b; exit 1 } }' mixed.txt
sf-fit --fit 1 --use homogeneous -o homonly.txt "$F/exact-hom.tsv" "$F/noisy.tsv" 2>/dev/null
grep -qx 'fit.1.blocks = 26' homonly.txt
grep -q '^alpha = 4.09999999' homonly.txt
! grep -q '^collapse.1.group.2' homonly.txt
# the closure objective (the default with 1, 2 and 3) recovers the seven
# constants it frees to 1e-6 from the same exact blocks, zeta held at 0.0004;
# the closure error it reports is 0 to rounding
sf-fit -o closure.txt "$F/exact-hom.tsv" "$F/exact-inhom.tsv" 2>cerr
grep -qx 'objective = closure' closure.txt
grep -qx 'fit.closure.free = alpha,phi_J,beta,vartheta,epsilon,phi_m,lambda' closure.txt
awk -F' = ' '
    BEGIN { v["alpha"]=4.1; v["phi_J"]=0.6555; v["beta"]=3; v["vartheta"]=0.06;
            v["epsilon"]=-10.98; v["phi_m"]=0.618; v["lambda"]=1.533 }
    ($1 in v) { split($2, x, " [+]- "); d = (x[1] - v[$1]) / v[$1]; if (d < 0) d = -d;
                if (d > 1e-6 || !(x[2] > 0)) { print "bad " $0; bad = 1 }; n++ }
    $1 == "zeta" && $2 != "0.00040000000000000002 +- 0" { print "zeta moved: " $0; bad = 1 }
    $1 ~ /^closure_error\.rms_log10_/ && !($2 < 1e-6) { print "closure error " $0; bad = 1 }
    END { if (n != 7) { print "expected 7 fitted parameters, got " n; exit 1 } exit bad }' closure.txt
grep -q 'closure fit (49 blocks, phi 0.48-0.6505' cerr
grep -q 'law: closure error on 49 blocks' cerr
