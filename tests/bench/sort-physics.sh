#!/bin/sh
# The spatial reordering (sort_every) changes the order of floating-point sums,
# not the physics: paired runs sorted (the integrator's default sort_every) and
# unsorted (sort_every 0) from one pre-sheared state, homogeneous simple shear,
# for both integrators; the stress averages (P, sigma_xy from the per-particle
# stress over the box volume) of the two must agree within their statistical
# errors (block averages). Prints a table (markdown) on stdout.
# Knobs: SF_SORT_BIN=DIR (default bin/), SF_SORT_N=3000, SF_SORT_PHI=0.55,
#   SF_SORT_VERLET_STRAIN="0.1 0.4" (pre-shear, measured window; shear rate 0.1, St 0.1),
#   SF_SORT_OD_STRAIN="0.5 3" (shear rate 0.01: the presets' physics), SF_SORT_BLOCKS=10.
set -e
top=$(cd "$(dirname "$0")/../.." && pwd)
bin=${SF_SORT_BIN:-$top/bin}
n=${SF_SORT_N:-3000}
phi=${SF_SORT_PHI:-0.55}
set -- ${SF_SORT_VERLET_STRAIN:-0.1 0.4}
vpre=$1 vrun=$2
set -- ${SF_SORT_OD_STRAIN:-0.5 3}
opre=$1 orun=$2
blocks=${SF_SORT_BLOCKS:-10}
py=/usr/bin/python3
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
export OMP_NUM_THREADS=1
scene() { # integrator rate sort_every|"" -> scene
    printf 'flow shear\n  shear_rate %s\nintegrator %s\n' "$2" "$1"
    [ -n "$3" ] && printf '  sort_every %s\n' "$3"
    printf 'effect contact\n  stiffness 1e4\neffect lubrication\n  h_c 0.001\n  h_max 0.05\n'
    printf 'effect lubrication_tangential\n  pump on\neffect drag\n  radius own\n'
}
"$bin/sf-init" -q -n "$n" -p "$phi" -b 20,20,20 -s 7 -o "$work/init.sf"
for integ in verlet overdamped; do
    if [ $integ = verlet ]; then rate=0.1 pre=$vpre run=$vrun; else rate=0.01 pre=$opre run=$orun; fi
    scene $integ $rate 0 > "$work/$integ-off.scene"
    scene $integ $rate "" > "$work/$integ-on.scene"
    nice "$bin/sf-run" -q -j 1 --strain "$pre" "$work/$integ-off.scene" -i "$work/init.sf" -o "$work/$integ-pre.sf"
    every=$(awk -v r="$run" 'BEGIN { printf "%.6g", r / 100 }')
    for k in off on; do
        /usr/bin/time -f '%U %S' -o "$work/$integ-$k.time" nice "$bin/sf-run" -q -j 1 --strain "$run" --every-strain "$every" \
            "$work/$integ-$k.scene" -i "$work/$integ-pre.sf" -o "$work/$integ-$k.sf"
    done
done
"$py" - "$work" "$blocks" "$top/python" <<'PY'
import sys
sys.path.insert(0, sys.argv[3])
import numpy as np, sfio
work, nb = sys.argv[1], int(sys.argv[2])
def series(path):
    P, S = [], []
    for fr in sfio.frames(path):
        st = np.asarray(fr["fields"]["stress"]).reshape(-1, 3, 3).sum(axis=0) / np.prod(fr["box"])
        P.append(np.trace(st) / 3); S.append(0.5 * (st[0, 1] + st[1, 0]))
    return np.array(P), np.array(S)
def mean_err(x):
    b = np.array_split(x, nb)
    m = np.array([v.mean() for v in b])
    return x.mean(), m.std(ddof=1) / np.sqrt(len(m))
print("| integrator | quantity | unsorted (sort_every 0) | sorted (default) | sorted - unsorted | difference / its error | CPU s unsorted, sorted |")
print("|---|---|---|---|---|---|---|")
for integ in ("verlet", "overdamped"):
    a, b = series(f"{work}/{integ}-off.sf"), series(f"{work}/{integ}-on.sf")
    ta = sum(map(float, open(f"{work}/{integ}-off.time").read().split()[:2]))
    tb = sum(map(float, open(f"{work}/{integ}-on.time").read().split()[:2]))
    for name, x, y in (("P = tr(sum Pi_i)/3V", a[0], b[0]), ("sum (Pi_i)_xy/V (sym.)", a[1], b[1])):
        (ma, ea), (mb, eb) = mean_err(x), mean_err(y)
        e = np.hypot(ea, eb)
        print(f"| {integ} ({len(x)} frames) | {name} | {ma:.5g} ± {ea:.2g} | {mb:.5g} ± {eb:.2g} | {mb - ma:.3g} | {(mb - ma) / e:.2f} | {ta:.1f}, {tb:.1f} |")
PY
