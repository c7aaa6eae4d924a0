#!/bin/sh
# Overdamped errors: an unconverged solve exits 1 naming the step and the
# residual; no drag (singular matrix) and dt_max above the stability limit are
# scene errors (exit 2).
export OMP_NUM_THREADS=1
sf-init -q -n 60 -p 0.55 -s 2 --shear-rate 0.01 -o init.sf || exit 1
expect() { # status pattern scene
    st=$1 pat=$2; shift 2
    printf '%b' "$1" > s.scene
    sf-run -n 5 s.scene < init.sf > out.sf 2> err.txt
    got=$?
    [ "$got" -eq "$st" ] || { echo "exit $got, expected $st"; cat err.txt; exit 1; }
    [ -z "$pat" ] || grep -q "$pat" err.txt || { echo "no '$pat' in:"; cat err.txt; exit 1; }
    [ "$(wc -l < err.txt)" -le 3 ] || { echo "too chatty:"; cat err.txt; exit 1; }
}
expect 1 '^sf-run: error: .*step 0: the resistance solve did not converge: relative residual .* after 1 iterations' \
    'flow shear\n shear_rate 0.01\nintegrator overdamped\n max_iterations 1\n tolerance 1e-12\neffect contact\neffect lubrication\neffect drag\n'
expect 2 'integrator overdamped needs effect drag' \
    'flow shear\n shear_rate 0.01\nintegrator overdamped\neffect contact\neffect lubrication\n'
expect 2 'dt_max = 1 is above the stability limit 0.472' \
    'flow rest\nintegrator overdamped\n dt_max 1\neffect contact\neffect lubrication\neffect drag\n'
# the same box converges with the defaults
expect 0 '' 'flow shear\n shear_rate 0.01\nintegrator overdamped\neffect contact\neffect lubrication\neffect drag\n'
exit 0
