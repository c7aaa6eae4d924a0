# The bootstrap is seeded (same seed, same law; another seed, other
# replicates), resamples realizations when the table has the column, and its
# spread agrees with the Jacobian sigma within a factor 1.5 when resampling
# blocks; --sigma bootstrap writes the bootstrap sd; --continuous is recorded.
set -e
F=$SF_FIXTURES/fit
sf-fit --fit 1 -b 100 -s 7 --bootstrap-unit block -o a.txt "$F/noisy.tsv" 2>/dev/null
sf-fit --fit 1 -b 100 -s 7 --bootstrap-unit block -o b.txt "$F/noisy.tsv" 2>/dev/null
grep -v '^#' a.txt > a1; grep -v '^#' b.txt > b1; cmp a1 b1
sf-fit --fit 1 -b 100 -s 8 --bootstrap-unit block -o c.txt "$F/noisy.tsv" 2>/dev/null
! cmp -s a.txt c.txt
grep -qx 'bootstrap.1.units = 120' a.txt
grep -qx 'bootstrap.1.replicates = 100' a.txt
awk -F' = ' '$1 == "alpha" { split($2, x, " [+]- "); s = x[2] } $1 == "bootstrap.1.alpha.sd" { b = $2 }
    END { r = b / s; if (!(r > 1/1.5 && r < 1.5)) { print "bootstrap sd " b " vs jacobian " s; exit 1 } }' a.txt
# realizations: 3 units, with a warning that this is coarse
sf-fit --fit 1 -b 20 -o r.txt "$F/noisy.tsv" 2>err
grep -qx 'bootstrap.1.units = 3' r.txt
grep -q 'only 3 bootstrap units' err
# sigma from the bootstrap
sf-fit --fit 1 -b 50 --bootstrap-unit block --sigma bootstrap -o s.txt "$F/noisy.tsv" 2>/dev/null
awk -F' = ' '$1 == "alpha" { split($2, x, " [+]- "); s = x[2] } $1 == "bootstrap.1.alpha.sd" { b = $2 }
    END { if (s != b) { print s " != " b; exit 1 } }' s.txt
# continuous relation (2) runs end to end and is recorded in the law
sf-fit --fit 2 --continuous -o k.txt "$SF_FIXTURES/fit/exact-hom.tsv" 2>/dev/null
grep -qx 'continuous = 1' k.txt
