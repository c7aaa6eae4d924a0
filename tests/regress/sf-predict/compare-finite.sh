# --compare never writes a non-finite number into a header or a table: a
# profile whose values are far from the prediction (J = 1e200, phi = 1e300)
# gives finite errors (the sums of squares used to overflow: '# compare_J rms
# inf ... nrms -nan' at exit 0), and one whose error cannot be a number (J =
# 5e-324, a relative error beyond the largest double) is refused with one line
# naming the profile, y and the value. A quantity the profile lacks is 'nan
# (no data)' with no made-up relative error beside it.
set -e
sf-predict -q --phi 0.57 -o p.tsv
edit() { # out column value: set the third row's column
    awk -F'\t' -v OFS='\t' -v c="$2" -v v="$3" 'FNR == 1 || /^#/ {print; next} {n++; if (n == 3) $c = v; print}' p.tsv > "$1"
}
edit hugeJ.tsv 3 1e200
edit hugephi.tsv 2 1e300
edit overJ.tsv 3 1.7e308
for f in hugeJ hugephi overJ; do
    sf-predict -q --compare $f.tsv -o c-$f.tsv
    grep '^# compare' c-$f.tsv > head-$f.txt
    if grep -iq 'inf\|-nan' head-$f.txt; then echo "$f: a non-finite number in the header" >&2; cat head-$f.txt >&2; exit 1; fi
done
grep -q '^# compare_J rms 1.0000000000000001e+199 max 9.9999999999999997e+199 n 100 nrms 1$' head-hugeJ.txt
grep -q '^# compare_phi rms 1.0000000000000001e+299 max 1.0000000000000001e+300 n 100 nrms 1$' head-hugephi.txt
grep -q '^# compare_J rms 1.7000000000000001e+307 max 1.6999999999999999e+308 n 100 nrms 1$' head-overJ.txt
# ordinary profiles keep their numbers to the last bit
sf-predict -q --compare p.tsv -o c.tsv
grep -q '^# compare_phi rms 0 max 0 n 100 nrms 0$' c.tsv
grep -q '^# compare_u nan (no data)$' c.tsv
if grep -q '^# compare_u_relative' c.tsv; then echo "a relative error of u, which has no data" >&2; exit 1; fi
edit tinyJ.tsv 3 5e-324
if sf-predict -q --compare tinyJ.tsv -o c-tiny.tsv 2> err; then echo "J = 5e-324 accepted" >&2; exit 1; else rc=$?; fi
[ "$rc" -eq 1 ] && [ "$(wc -l < err)" -eq 1 ] &&
    grep -q "^sf-predict: error: --compare: tinyJ.tsv: y = 2.5: J = 4.94066e-324, whose error against the prediction (.*) is not a finite number: not a profile of this flow$" err ||
    { echo "exit $rc" >&2; cat err >&2; exit 1; }
[ ! -e c-tiny.tsv ] && [ ! -e c-tiny.tsv.part ]
echo ok
