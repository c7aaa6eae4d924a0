# --law paper prints the paper's constants in sf-law(5) format; reading it back
# (--law FILE) reproduces every parameter line exactly.
set -e
sf-fit --law paper -o paper.txt
head -1 paper.txt | grep -qx '# sf-law 1'
grep -q '^# history 2000-01-01T00:00:00Z sf-fit --law paper -o paper.txt$' paper.txt
# values against the paper's constants (SPEC §5.1), sigma 0
awk -F' = ' '
    BEGIN { v["alpha"]=4.1; v["phi_J"]=0.6555; v["beta"]=3; v["vartheta"]=0.06; v["a"]=1.44; v["b"]=2.5;
            v["n1"]=2; v["n2"]=1.33; v["J_switch"]=0.001; v["epsilon"]=-10.98; v["phi_m"]=0.618;
            v["zeta"]=0.0004; v["lambda"]=1.533; v["p"]=0.8; v["q"]=1.2 }
    ($1 in v) { split($2, x, " [+]- "); d = x[1] - v[$1]; if (d < 0) d = -d;
                if (d > 1e-15 * (v[$1] < 0 ? -v[$1] : v[$1]) || x[2] != 0) { print "bad " $0; bad = 1 }; n++ }
    END { if (n != 15) { print "expected 15 parameters, got " n; exit 1 } exit bad }' paper.txt
grep -qx 'continuous = 0' paper.txt
sf-fit --law paper.txt -o again.txt
grep -v '^#' paper.txt > a
grep -v '^#' again.txt > b
cmp a b
# to stdout as well
sf-fit --law paper | grep -qx 'alpha = 4.0999999999999996 +- 0'
# an operand with --law is a usage error
set +e
sf-fit --law paper "$SF_FIXTURES/fit/exact-hom.tsv" 2>err; rc=$?
set -e
test $rc -eq 2 && grep -q 'unexpected operand' err
