# Achieved phi within 0.1% of the target from 0.30 to 0.64 (about 2000
# particles at 0.64), every pair overlap below 0.01 a by brute force, and the
# paper's default geometry (SPEC E5: N = 1530 at phi 0.60 in 20 x 50 x 20;
# sf-init picks 1531 with 765 large, which is closer to 0.60).
set -e
check="$SF_PYTHON $SF_TOP/tests/regress/sf-init/sfcheck.py"
for phi in 0.30 0.40 0.50 0.55 0.60 0.62 0.64; do
    sf-init -q --box 29,29,29 --phi $phi --seed 7 > p$phi.sf
    $check p$phi.sf phi=$phi,0.001 overlap=0.01 wrapped species rest key=seed:7
done
sf-init --phi 0.60 > default.sf 2> default.err
$check default.sf phi=0.60,0.001 overlap=0.01 key=box:"20 50 20"
grep -a -q '^n 153[01]$' default.sf
# the report on stderr names the achieved phi and the largest overlap
grep -q 'phi 0.60' default.err
grep -q 'largest overlap 0.0' default.err
# a looser tolerance is honoured, a count fixes N and scales nothing without --phi
sf-init -q --box 20,20,20 -n 400 --max-overlap 0.05 > n400.sf
$check n400.sf key=n:400 key=box:"20 20 20" overlap=0.05 key=sf.init.max_overlap_limit:0.050000000000000003
# aspect FILE RATIO: the box of FILE has Ly/Lx = RATIO and Lx = Lz
aspect() {
    "$SF_PYTHON" -c "
import sys
for line in open('$1', 'rb'):
    if line.startswith(b'box '):
        lx, ly, lz = map(float, line.split()[1:])
        sys.exit(0 if abs(ly / lx - $2) < 1e-12 and lx == lz else 1)
sys.exit(1)"
}
# count and phi together: the box keeps its aspect ratio and is scaled to fit
sf-init -q --box 10,20,10 -n 600 --phi 0.5 > scaled.sf
$check scaled.sf key=n:600 phi=0.5,1e-12 overlap=0.01
aspect scaled.sf 2
# a count alone honours the default phi 0.60 in the default box's aspect (20:50:20)
sf-init -q -n 100 > n100.sf
$check n100.sf key=n:100 phi=0.60,1e-12 overlap=0.01
aspect n100.sf 2.5
