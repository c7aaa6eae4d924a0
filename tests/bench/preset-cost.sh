#!/bin/sh
# What a whole pipelines/ preset costs (issue 15 item 4): one slice of every
# kind of case (each homogeneous phi, each Kolmogorov L_y x phi, each
# validation flow; the equilibration from the packing inside each slice) run
# for a fraction of its strain, and the preset's total CPU extrapolated from
# the measured rates:
#     CPU_total = sum over cases of R_case (CPU(a) + C0 + rho_case N_case (S_case - gamma_a))
# The preset's cases are read from make (make -n of pipelines/paper.mk), never
# copied; tests/bench/preset_cost.py has the details and writes
# tests/bench/RESULTS-preset-cost.md: the formula, each case's rate and share,
# the totals against the target (SIZE=paper, default integrator, <= 6 CPU h),
# and the SIZE=production extrapolation against the real study
# (pipelines/results/production/cpu.tsv).
# Knobs (environment):
#   SF_PRESET_LIST="paper paper:INTEGRATOR=overdamped production small"
#                  presets, each SIZE[:VAR=VALUE,...] (make variables given to the preset)
#   SF_PRESET_REPEAT=3            repeats of every slice (medians, [min, max])
#   SF_PRESET_OD_STRAIN="0.2 0.5"     the two strains a, b of an overdamped slice (b widened below SF_PRESET_OD_WORK=1000 particle-strains)
#   SF_PRESET_VERLET_STEPS="400 2000" the two step counts of a Verlet slice (b widened below SF_PRESET_VERLET_WORK=2e6 particle-steps)
#   SF_PRESET_CASES=REGEX         only the cases whose name matches (a quick run; partial totals)
#   SF_PRESET_NICE="nice -n 5"    SF_PRESET_OUT=FILE (default tests/bench/RESULTS-preset-cost.md)
# A quick look: SF_PRESET_LIST=small SF_PRESET_REPEAT=1 SF_PRESET_OUT=/tmp/p.md sh tests/bench/preset-cost.sh
set -e
top=$(cd "$(dirname "$0")/../.." && pwd)
[ -x "$top/bin/sf-run" ] || { echo "preset-cost: no $top/bin/sf-run (make first)" >&2; exit 1; }
export OMP_NUM_THREADS=1
exec /usr/bin/python3 "$top/tests/bench/preset_cost.py"
