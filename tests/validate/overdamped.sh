#!/bin/sh
# Slow physics check (issue 7): mu, J and P/(eta gdot) from the overdamped
# integrator and from Verlet at St = 1e-3 agree within their error bars, at
# phi = 0.55 and 0.60, for both lubrication models (squeeze only; squeeze +
# tangential log terms). Each case: sf-init, an overdamped pre-shear, then
# both integrators from the same sheared state; 4-block error bars; pass when
# |a - b| <= 2 sqrt(ea^2 + eb^2) for every quantity.
# Knobs: VALIDATE_N (800), VALIDATE_PRESHEAR (2), VALIDATE_STRAIN (3),
# VALIDATE_PHI ("0.55 0.60"), VALIDATE_LUB ("squeeze full"), VALIDATE_ST (1e-3),
# VALIDATE_BIN (binaries, default bin/), VALIDATE_WORK (folder of the runs),
# VALIDATE_REUSE=1 (keep the runs already in VALIDATE_WORK: delete o.sf to rerun
# only the overdamped side against the stored Verlet one), OMP_NUM_THREADS. At the defaults Verlet
# costs ~1e7 steps per strain: hours. Run on 2026-12-13 (N = 800, St = 1e-3,
# VALIDATE_PRESHEAR=1 VALIDATE_STRAIN=1, both phi in parallel): 1100-2600 CPU s
# of Verlet per case, all 12 comparisons pass (tests/bench/RESULTS-overdamped.md).
# Prints the CPU seconds (user+sys) of every run.
set -e
top=$(cd "$(dirname "$0")/../.." && pwd)
PATH="${VALIDATE_BIN:-$top/bin}:$PATH"
rheo="/usr/bin/python3 $top/tests/bench/overdamped_rheo.py"
work=${VALIDATE_WORK:-$(mktemp -d)}
st=${VALIDATE_ST:-1e-3}
status=0
scene() { # integrator-lines lub
    printf 'flow shear\n  shear_rate %s\n%b' "$st" "$1"
    printf 'effect contact\n  stiffness 1e4\neffect lubrication\n'
    [ "$2" = full ] && printf 'effect lubrication_tangential\n'
    printf 'effect drag\n'
}
for lub in ${VALIDATE_LUB:-squeeze full}; do
for phi in ${VALIDATE_PHI:-0.55 0.60}; do
    d="$work/$lub-$phi"; mkdir -p "$d"
    have() { [ -n "${VALIDATE_REUSE:-}" ] && [ -s "$1" ]; }
    have "$d/init.sf" || sf-init -q -n "${VALIDATE_N:-800}" -p "$phi" -s 1 --shear-rate "$st" -o "$d/init.sf"
    scene 'integrator overdamped\n' "$lub" > "$d/o.scene"
    scene 'integrator verlet\n' "$lub" > "$d/v.scene"
    have "$d/pre.sf" || sf-run -q --strain "${VALIDATE_PRESHEAR:-2}" -i "$d/init.sf" -o "$d/pre.sf" "$d/o.scene"
    S=${VALIDATE_STRAIN:-3}
    # a frame every 0.01 strain for both
    have "$d/o.sf" || /usr/bin/time -f '%U %S' -o "$d/o.time" \
        sf-run -q --strain "$S" --every-strain 0.01 -i "$d/pre.sf" -o "$d/o.sf" "$d/o.scene"
    ve=$(awk -v s="$st" 'BEGIN { printf "%d", 0.01 / (s * 0.2 * 4 / 9 * 1e-3) }')
    have "$d/v.sf" || /usr/bin/time -f '%U %S' -o "$d/v.time" \
        sf-run -q --strain "$S" -e "$ve" -i "$d/pre.sf" -o "$d/v.sf" "$d/v.scene"
    echo "$lub phi=$phi: N ${VALIDATE_N:-800}, St $st, strain $S after ${VALIDATE_PRESHEAR:-2}; CPU s overdamped $(awk '{ print $1 + $2 }' "$d/o.time"), verlet $(awk '{ print $1 + $2 }' "$d/v.time")"
    set -- $($rheo "$d/o.sf" 0); o_mu=$3 o_emu=$4 o_p=$5 o_ep=$6 o_j=$7 o_ej=$8
    set -- $($rheo "$d/v.sf" 0); v_mu=$3 v_emu=$4 v_p=$5 v_ep=$6 v_j=$7 v_ej=$8
    # paired: the overdamped frames against Verlet's interpolated to their times (the
    # trajectories stay correlated over the window at small St); informational
    set -- $($rheo "$d/o.sf" 0 "$d/v.sf")
    echo "$lub phi=$phi paired overdamped/verlet - 1: mu $(awk -v a="$1" -v b="$2" 'BEGIN { printf "%+.2f ± %.2f%%", 100 * a, 100 * b }'), P $(awk -v a="$3" -v b="$4" 'BEGIN { printf "%+.2f ± %.2f%%", 100 * a, 100 * b }')"
    for q in "mu $o_mu $o_emu $v_mu $v_emu" "P/(eta*gdot) $o_p $o_ep $v_p $v_ep" "J $o_j $o_ej $v_j $v_ej"; do
        set -- $q
        ok=$(awk -v a="$2" -v ea="$3" -v b="$4" -v eb="$5" 'BEGIN { print ((a - b)^2 <= 4 * (ea^2 + eb^2)) ? "ok" : "DIFFER" }')
        echo "$lub phi=$phi $1: overdamped $2 ± $3, verlet $4 ± $5: $ok"
        [ "$ok" = ok ] || status=1
    done
done
done
exit $status
