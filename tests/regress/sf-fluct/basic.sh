# sf-fluct on an affine shear frame: the fields and metadata are added, the
# self switch is recorded, delta_u stays below the window's spread G*eps,
# a too-narrow window warns, and frames stream through unchanged otherwise.
set -e
sf-init -q -b 8,10,8 -p 0.4 --shear-rate 0.5 -o s.sfs
cat s.sfs s.sfs s.sfs | sf-fluct -e 0.3 > f.sfs 2> err.txt
! grep -q warning err.txt
sf-bin -q f.sfs > p.tsv
grep -q '^# frames 3$' p.tsv
grep -q '^# fluct_epsilon 0.29999999999999999$' p.tsv
grep -q '^# fluct_self included$' p.tsv
awk -F'\t' 'FNR == 1 {for (i = 1; i <= NF; i++) c[$i] = i; next}
    !/^#/ && $c["N"] > 0 { d = $c["delta_u"]; if (d == "nan" || d < 0 || d > 0.5 * 0.3) bad = 1; n++ }
    END { if (bad || n < 5) exit 1 }' p.tsv
sf-fluct -q --exclude-self -c 3 s.sfs | sf-bin -q > x.tsv
grep -q '^# fluct_self excluded$' x.tsv
sf-fluct -e 0.05 s.sfs > /dev/null 2> err.txt
# one line for the whole input, saying what to change
[ "$(grep -c warning err.txt)" -eq 1 ]
grep -q 'warning: [0-9]* of [0-9]* frames had a mean delta_u window count below 3 (mean .* with epsilon 0.05 a): .*--epsilon [0-9.e+-]* would hold about 6' err.txt
# the history line is appended
sf-fluct -q -e 0.3 -o g.sfs s.sfs
sf-bin -q g.sfs | grep -q '^# history .*sf-fluct -q -e 0.3'
echo ok
