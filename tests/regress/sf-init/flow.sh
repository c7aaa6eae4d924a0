# Initial velocities: affine shear with a Lees-Edwards boundary, Kolmogorov
# sin and sin^3 profiles; and the option combinations that make no sense.
set -e
check="$SF_PYTHON $SF_TOP/tests/regress/sf-init/sfcheck.py"
sf-init -q --box 12,12,12 --phi 0.4 --shear-rate 0.5 > shear.sf
$check shear.sf shear=0.5 key=sf.init.flow:shear key=sf.init.shear_rate:0.5
sf-init -q --box 12,12,12 --phi 0.4 --flow shear --shear-rate -2 > shear2.sf
$check shear2.sf shear=-2
sf-init -q --box 12,12,12 --phi 0.4 --flow kolmogorov --amplitude 0.1 > kol.sf
$check kol.sf sin=0.1 key=sf.init.amplitude:0.10000000000000001
sf-init -q --box 12,12,12 --phi 0.4 --flow sin3 --amplitude 2 > sin3.sf
$check sin3.sf sin3=2
sf-init -q --box 12,12,12 --phi 0.4 --flow harmonics --amplitude 0.3 --modes 1:1,2:0.3,3:-0.1:90 > harm.sf
$check harm.sf harmonics=0.3:1:1:0:2:0.3:0:3:-0.1:90 key=sf.init.modes:1:1,2:0.3,3:-0.1:90
sf-init -q --box 12,12,12 --phi 0.4 --flow rest > rest.sf
$check rest.sf rest
expect2() { # pattern args...
    pat=$1; shift
    if sf-init "$@" > out.sf 2> err.txt; then echo "sf-init $* succeeded" >&2; exit 1
    else st=$?; fi
    [ "$st" -eq 2 ] || { echo "sf-init $*: exit $st, expected 2" >&2; cat err.txt >&2; exit 1; }
    grep -q -- "$pat" err.txt || { echo "sf-init $*: no '$pat' in:" >&2; cat err.txt >&2; exit 1; }
}
expect2 '^sf-init: error: --shear-rate:' --flow kolmogorov --amplitude 1 --shear-rate 1
expect2 '^sf-init: error: --flow: shear needs --shear-rate' --flow shear
expect2 '^sf-init: error: --flow: kolmogorov needs --amplitude' --flow kolmogorov
expect2 '^sf-init: error: --amplitude:' --amplitude 1
expect2 '^sf-init: error: --flow:' --flow couette
expect2 '^sf-init: error: --flow: harmonics needs --modes' --flow harmonics --amplitude 1
expect2 '^sf-init: error: --modes: only for --flow harmonics' --flow kolmogorov --amplitude 1 --modes 1:1
expect2 '^sf-init: error: --modes: expected N:AMPLITUDE' --flow harmonics --amplitude 1 --modes 1:1,0:2
