#!/bin/sh
# How sf-run's cost grows with N (issue 15 item 3): CPU seconds per particle
# per unit strain and peak memory per particle from N = 1e3 to 1e5, for the
# Verlet and the overdamped integrator, with LAMMPS on the same packing (same
# dt, same step count) beside the Verlet runs.
#
# Packing: sf-init -n N -p PHI -b 20,20,20 -s 1 (a cube grown with N, so phi
# is the same at every N), at rest. Physics: the presets' (pipelines/common.mk):
# simple shear (Lees-Edwards) at shear rate 0.01 = St, contact k = 1e4,
# lubrication h_c 0.001 a, h_max 0.05 a, tangential terms with the pump, drag.
# Verlet: dt = 0.2 tau_lub (8.9e-5), 1.125e6 steps per strain; LAMMPS:
# tests/bench/lammps/bench.in with flaglog 1 (its log terms), same dt.
# Overdamped: the integrator's defaults (heun, disp_max 0.08, dt_max 0.85 of
# the stability limit: about 250 steps per strain at St 0.01).
#
# Cost: CPU = user + sys seconds (/usr/bin/time), one thread (-j 1,
# OMP_NUM_THREADS=1), start-up removed by the difference of two run lengths:
#   Verlet:     rate = (CPU(S steps) - CPU(0 steps)) / (N S)   [s per particle-step]
#               (S = SF_SCALE_VERLET_WORK / N, at least SF_SCALE_VERLET_MIN_STEPS)
#   overdamped: rate = (CPU(strain s2) - CPU(strain s1)) / (N (s2 - s1))
#               [s per particle per strain]; both runs start from the same packing,
#               so every N is measured over the same strain window (s1, s2]. Below
#               SF_SCALE_OD_WORK particles each timing is k = ceil(SF_SCALE_OD_WORK / N)
#               back-to-back runs (one /usr/bin/time), divided by k, so the window's
#               CPU stays well above the clock's 10 ms resolution.
# Memory: peak RSS (/usr/bin/time %M) of the longer run over N.
# Each repeat runs every N, and for each N sf Verlet, LAMMPS and sf overdamped in
# turn (interleaved), so slow load changes hit both codes and all sizes alike; the
# tables give medians with [min, max] over the repeats, and sf/LAMMPS and the
# growth from the smallest N as medians of per-repeat ratios.
# Every run is under nice (SF_SCALE_NICE, default "nice -n 5").
# Writes tests/bench/RESULTS-scaling.md and RESULTS-scaling.png (gnuplot), or
# SF_SCALE_OUT (the .png beside it).
#
# Knobs (environment):
#   SF_SCALE_N="1000 3000 10000 30000 100000"   SF_SCALE_PHI=0.55   SF_SCALE_REPEAT=3
#   SF_SCALE_VERLET_WORK=2e7 (particle-steps per Verlet run)   SF_SCALE_VERLET_MIN_STEPS=200
#   SF_SCALE_OD_STRAIN="0.02 0.06" (the two overdamped run lengths)   SF_SCALE_OD_WORK=30000
#   SF_SCALE_LAMMPS=lmp ("" = skip LAMMPS)   SF_SCALE_VERLET=1 / SF_SCALE_OD=1 (0 = skip)
#   SF_SCALE_BIN=DIR (the binaries to measure; default bin/: give a frozen copy when bin/ may be rebuilt during the run)
#   SF_SCALE_BASE=DIR (a baseline build's binaries, measured interleaved beside SF_SCALE_BIN: for every N in
#     every repeat its sf Verlet right after the measured one and its overdamped right after the measured one;
#     an extra table gives both, the speed-up base/new as a median of per-repeat ratios, and both growths)
# A quick look: SF_SCALE_N="1000 3000" SF_SCALE_REPEAT=1 SF_SCALE_VERLET_WORK=2e6 sh tests/bench/scaling.sh
set -e
top=$(cd "$(dirname "$0")/../.." && pwd)
bin="${SF_SCALE_BIN:-$top/bin}"
base=${SF_SCALE_BASE:-}
sizes=${SF_SCALE_N:-1000 3000 10000 30000 100000}
phi=${SF_SCALE_PHI:-0.55}
repeat=${SF_SCALE_REPEAT:-3}
vwork=${SF_SCALE_VERLET_WORK:-2e7}
vmin=${SF_SCALE_VERLET_MIN_STEPS:-200}
set -- ${SF_SCALE_OD_STRAIN:-0.02 0.06}
s1=$1 s2=$2
odwork=${SF_SCALE_OD_WORK:-30000}
do_v=${SF_SCALE_VERLET:-1}
do_o=${SF_SCALE_OD:-1}
nice=${SF_SCALE_NICE-nice -n 5}
lmp=${SF_SCALE_LAMMPS-lmp}
py=/usr/bin/python3
[ -n "$lmp" ] && ! command -v "$lmp" >/dev/null 2>&1 && { echo "scaling: no $lmp: LAMMPS skipped" >&2; lmp=""; }
[ -n "$lmp" ] && ! "$py" -c 'import h5py' 2>/dev/null && { echo "scaling: no h5py for $py: LAMMPS skipped" >&2; lmp=""; }
[ "$do_v" = 1 ] || lmp=""
out=${SF_SCALE_OUT:-$top/tests/bench/RESULTS-scaling.md}
png=${out%.md}.png
export OMP_NUM_THREADS=1
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
dt=$(awk 'BEGIN { printf "%.17g", 0.2 * 4.0 / 9.0 * 0.001 }')   # 0.2 tau_lub (small-small, h_c 0.001 a)
rate=0.01
scene() { # integrator -> the presets' physics under that integrator
    printf 'flow shear\n  shear_rate %s\nintegrator %s\n' "$rate" "$1"
    printf 'effect contact\n  stiffness 1e4\neffect lubrication\n  h_c 0.001\n  h_max 0.05\n'
    printf 'effect lubrication_tangential\n  pump on\neffect drag\n  radius own\n'
}
scene verlet > "$work/verlet.scene"
scene overdamped > "$work/overdamped.scene"
# timed FILE K command...: K back-to-back runs in one timing; FILE gets "user+sys maxrss_kB" of one run (CPU / K)
# (its own variable names: a shell function shares the caller's, and k, f are the caller's)
timed() {
    t_f=$1 t_k=$2; shift 2
    if /usr/bin/time -f '%U %S %M' -o "$t_f.raw" sh -c 'k=$1; shift; i=0; while [ $i -lt $k ]; do "$@" >/dev/null 2>&1 || exit 1; i=$((i + 1)); done' sh "$t_k" $nice "$@"; then
        awk -v k="$t_k" '{ printf "%.6g %d\n", ($1 + $2) / k, $3 }' "$t_f.raw" > "$t_f"
    else
        echo "scaling: failed: $*" >&2; echo "NaN NaN" > "$t_f"
    fi
}
stats() { # numbers on stdin -> "median min max"
    tr ' ' '\n' | grep -v '^$' | grep -v NaN | sort -g |
        awk '{ a[NR] = $1 } END { if (NR) printf "%.4g %.4g %.4g", (NR % 2 ? a[(NR + 1) / 2] : (a[NR / 2] + a[NR / 2 + 1]) / 2), a[1], a[NR]; else printf "NaN NaN NaN" }'
}
hdr() { grep -a "^$2 " "$1" | tail -n 1 | cut -d' ' -f2; }
load0=$(cut -d' ' -f1-3 /proc/loadavg)
build=$(git -C "$top" describe --always --dirty 2>/dev/null || echo unknown)
start=$(date -u +%Y-%m-%dT%H:%M:%SZ)
: > "$work/rows"
# the packings, once per N
for n in $sizes; do
    d="$work/$n"; mkdir -p "$d"
    $nice "$bin/sf-init" -q -n "$n" -p "$phi" -b 20,20,20 -s 1 -o "$d/init.h5"
    N=$("$bin/sf-bin" -q -n 1 "$d/init.h5" | awk -F'\t' 'NR == 1 { for (i = 1; i <= NF; i++) if ($i == "N") c = i; next } !/^#/ { printf "%d", $c; exit }')
    box=$(h5dump -d /particles/all/box/edges/value "$d/init.h5" 2>/dev/null | awk '/\(0,[0-9],0\):/ { d = substr($1, 4, 1) + 1; sub(/^[^:]*: */, ""); split($0, v, /, */); printf "%s%.4g", (d > 1 ? "x" : ""), v[d] }')
    [ -n "$box" ] || box=$(awk -v n="$N" -v p="$phi" 'BEGIN { printf "%.4g^3", (n * 7.84 / p) ^ (1 / 3) }')
    [ -n "$lmp" ] && "$py" "$top/tests/bench/lammps/sf2data.py" "$d/init.h5" "$d/init.data" shear
    echo "$N" > "$d/N"; echo "$box" > "$d/box"
    awk -v w="$vwork" -v n="$N" -v m="$vmin" 'BEGIN { s = int(w / n + 0.5); print (s < m) ? m : s }' > "$d/vsteps"
    awk -v w="$odwork" -v n="$N" 'BEGIN { k = int((w + n - 1) / n); print (k < 1) ? 1 : k }' > "$d/k"
    for f in vr lr ratio vm lm vsh orr om osh load vgrow ogrow bvr bor vspeed ospeed bratio bogrow bvgrow; do : > "$d/$f"; done
done
# the measurements: every N in every repeat (sizes interleaved too, so that the growth
# from the smallest N is also a per-repeat ratio, not one of two different hours' loads)
r=0
while [ $r -lt "$repeat" ]; do
    r=$((r + 1))
    for n in $sizes; do
        d="$work/$n"; N=$(cat "$d/N"); vsteps=$(cat "$d/vsteps"); k=$(cat "$d/k")
        printf '%s ' "$(cut -d' ' -f1 /proc/loadavg)" >> "$d/load"
        v="" l="" o=""
        if [ "$do_v" = 1 ]; then
            timed "$work/v0" 1 "$bin/sf-run" -q -j 1 --dt "$dt" -n 0 "$work/verlet.scene" -i "$d/init.h5"
            timed "$work/v1" 1 "$bin/sf-run" -q -j 1 --dt "$dt" -n "$vsteps" "$work/verlet.scene" -i "$d/init.h5"
            v=$(awk -v n="$N" -v s="$vsteps" '{ t[NR] = $1 } END { d = t[2] - t[1]; printf "%.6g", (d > 0) ? d / (n * s) : "NaN" }' "$work/v0" "$work/v1")
            printf '%s ' "$v" >> "$d/vr"; printf '%s ' "$(cut -d' ' -f2 "$work/v1")" >> "$d/vm"
            printf '%s ' "$(awk '{ t[NR] = $1 } END { printf "%.3g", t[1] / t[2] }' "$work/v0" "$work/v1")" >> "$d/vsh"
            if [ -n "$base" ]; then
                timed "$work/bv0" 1 "$base/sf-run" -q -j 1 --dt "$dt" -n 0 "$work/verlet.scene" -i "$d/init.h5"
                timed "$work/bv1" 1 "$base/sf-run" -q -j 1 --dt "$dt" -n "$vsteps" "$work/verlet.scene" -i "$d/init.h5"
                bv=$(awk -v n="$N" -v s="$vsteps" '{ t[NR] = $1 } END { d = t[2] - t[1]; printf "%.6g", (d > 0) ? d / (n * s) : "NaN" }' "$work/bv0" "$work/bv1")
                printf '%s ' "$bv" >> "$d/bvr"
                printf '%s ' "$(awk -v a="$v" -v b="$bv" 'BEGIN { if (a + 0 > 0 && b + 0 > 0) printf "%.4g", b / a; else print "NaN" }')" >> "$d/vspeed"
            fi
            if [ -n "$lmp" ]; then
                for s in 0 "$vsteps"; do
                    timed "$work/l$s" 1 "$lmp" -log none -screen none -in "$top/tests/bench/lammps/bench.in" \
                        -var data "$d/init.data" -var flaglog 1 -var steps "$s" -var rate "$rate" -var dt "$dt"
                done
                l=$(awk -v n="$N" -v s="$vsteps" '{ t[NR] = $1 } END { d = t[2] - t[1]; printf "%.6g", (d > 0) ? d / (n * s) : "NaN" }' "$work/l0" "$work/l$vsteps")
                printf '%s ' "$l" >> "$d/lr"; printf '%s ' "$(cut -d' ' -f2 "$work/l$vsteps")" >> "$d/lm"
                printf '%s ' "$(awk -v a="$v" -v b="$l" 'BEGIN { if (a + 0 > 0 && b + 0 > 0) printf "%.4g", b / a; else print "NaN" }')" >> "$d/ratio"
                [ -n "$base" ] && printf '%s ' "$(awk -v a="$bv" -v b="$l" 'BEGIN { if (a + 0 > 0 && b + 0 > 0) printf "%.4g", b / a; else print "NaN" }')" >> "$d/bratio"
            fi
        fi
        if [ "$do_o" = 1 ]; then
            timed "$work/o1" "$k" "$bin/sf-run" -q -j 1 --strain "$s1" "$work/overdamped.scene" -i "$d/init.h5" -o "$work/o1.sf"
            timed "$work/o2" "$k" "$bin/sf-run" -q -j 1 --strain "$s2" "$work/overdamped.scene" -i "$d/init.h5" -o "$work/o2.sf"
            # the strain each run reached (a whole number of steps)
            e1=$(awk -v t="$(hdr "$work/o1.sf" time)" -v g="$rate" 'BEGIN { printf "%.8g", t * g }')
            e2=$(awk -v t="$(hdr "$work/o2.sf" time)" -v g="$rate" 'BEGIN { printf "%.8g", t * g }')
            o=$(awk -v n="$N" -v a="$e1" -v b="$e2" '{ t[NR] = $1 } END { d = t[2] - t[1]; printf "%.6g", (d > 0 && b > a) ? d / (n * (b - a)) : "NaN" }' "$work/o1" "$work/o2")
            printf '%s ' "$o" >> "$d/orr"; printf '%s ' "$(cut -d' ' -f2 "$work/o2")" >> "$d/om"
            printf '%s ' "$(awk '{ t[NR] = $1 } END { printf "%.3g", t[1] / t[2] }' "$work/o1" "$work/o2")" >> "$d/osh"
            if [ -n "$base" ]; then
                timed "$work/bo1" "$k" "$base/sf-run" -q -j 1 --strain "$s1" "$work/overdamped.scene" -i "$d/init.h5" -o "$work/bo1.sf"
                timed "$work/bo2" "$k" "$base/sf-run" -q -j 1 --strain "$s2" "$work/overdamped.scene" -i "$d/init.h5" -o "$work/bo2.sf"
                b1=$(awk -v t="$(hdr "$work/bo1.sf" time)" -v g="$rate" 'BEGIN { printf "%.8g", t * g }')
                b2=$(awk -v t="$(hdr "$work/bo2.sf" time)" -v g="$rate" 'BEGIN { printf "%.8g", t * g }')
                bo=$(awk -v n="$N" -v a="$b1" -v b="$b2" '{ t[NR] = $1 } END { d = t[2] - t[1]; printf "%.6g", (d > 0 && b > a) ? d / (n * (b - a)) : "NaN" }' "$work/bo1" "$work/bo2")
                printf '%s ' "$bo" >> "$d/bor"
                printf '%s ' "$(awk -v a="$o" -v b="$bo" 'BEGIN { if (a + 0 > 0 && b + 0 > 0) printf "%.4g", b / a; else print "NaN" }')" >> "$d/ospeed"
            fi
            awk -v a="$(hdr "$work/o1.sf" sf.run.solver_iterations_total)" -v b="$(hdr "$work/o2.sf" sf.run.solver_iterations_total)" \
                -v c="$(hdr "$work/o1.sf" sf.run.solver_solves)" -v d="$(hdr "$work/o2.sf" sf.run.solver_solves)" \
                -v s1="$(hdr "$work/o1.sf" step)" -v s2="$(hdr "$work/o2.sf" step)" \
                'BEGIN { printf "%d %d %.3g\n", s2 - s1, d - c, (d > c) ? (b - a) / (d - c) : "NaN" }' > "$d/oit"
        fi
        # growth from the smallest N, within this repeat
        n0=${sizes%% *}
        [ "$n" = "$n0" ] && { echo "$v" > "$work/v.$n0"; echo "$o" > "$work/o.$n0"; echo "${bv:-}" > "$work/bv.$n0"; echo "${bo:-}" > "$work/bo.$n0"; }
        printf '%s ' "$(awk -v a="${bv:-}" -v b="$(cat "$work/bv.$n0" 2>/dev/null)" 'BEGIN { if (a + 0 > 0 && b + 0 > 0) printf "%.4g", a / b; else print "NaN" }')" >> "$d/bvgrow"
        printf '%s ' "$(awk -v a="${bo:-}" -v b="$(cat "$work/bo.$n0" 2>/dev/null)" 'BEGIN { if (a + 0 > 0 && b + 0 > 0) printf "%.4g", a / b; else print "NaN" }')" >> "$d/bogrow"
        printf '%s ' "$(awk -v a="$v" -v b="$(cat "$work/v.$n0" 2>/dev/null)" 'BEGIN { if (a + 0 > 0 && b + 0 > 0) printf "%.4g", a / b; else print "NaN" }')" >> "$d/vgrow"
        printf '%s ' "$(awk -v a="$o" -v b="$(cat "$work/o.$n0" 2>/dev/null)" 'BEGIN { if (a + 0 > 0 && b + 0 > 0) printf "%.4g", a / b; else print "NaN" }')" >> "$d/ogrow"
        echo "scaling: repeat $r N=$N: verlet ${v:-} s/particle-step, lammps ${l:-}, overdamped ${o:-} s/particle/strain (steps, solves, it/solve: $(cat "$d/oit" 2>/dev/null))${base:+; baseline verlet ${bv:-}, overdamped ${bo:-}}" >&2
    done
done
# one row per N: N box vsteps | verlet med min max | lammps med min max | ratio med min max | od med min max |
#   od-window (steps solves it/solve) | rss verlet, lammps, od [kB] | start-up shares v, od | k | load min-max |
#   growth from the smallest N: verlet med min max | od med min max
: > "$work/rows"
for n in $sizes; do
    d="$work/$n"
    {
        printf '%s %s %s ' "$(cat "$d/N")" "$(cat "$d/box")" "$(cat "$d/vsteps")"
        for f in vr lr ratio orr; do printf '%s ' "$(stats < "$d/$f")"; done
        printf '%s ' "$(cat "$d/oit" 2>/dev/null || echo NaN NaN NaN)"
        for f in vm lm om; do printf '%s ' "$(stats < "$d/$f" | cut -d' ' -f1)"; done
        printf '%s %s %s ' "$(stats < "$d/vsh" | cut -d' ' -f1)" "$(stats < "$d/osh" | cut -d' ' -f1)" "$(cat "$d/k")"
        printf '%s ' "$(tr ' ' '\n' < "$d/load" | grep -v '^$' | sort -g | awk 'NR == 1 { a = $1 } { b = $1 } END { printf "%s-%s", a, b }')"
        printf '%s %s ' "$(stats < "$d/vgrow")" "$(stats < "$d/ogrow")"
        # 32.. the baseline: verlet, od | speed-ups verlet, od | LAMMPS/baseline | growths od, verlet
        for f in bvr bor vspeed ospeed bratio bogrow bvgrow; do printf '%s ' "$(stats < "$d/$f")"; done
        echo
    } >> "$work/rows"
done
load1=$(cut -d' ' -f1-3 /proc/loadavg)
end=$(date -u +%Y-%m-%dT%H:%M:%SZ)
cp "$work/rows" "$out.rows.tmp.$$"
# the table
vsps=$(awk -v g="$rate" -v d="$dt" 'BEGIN { printf "%.6g", 1 / (g * d) }')
{
echo "# How sf-run's cost grows with N"
echo
echo "Command: \`$(env | grep '^SF_SCALE_' | sort | tr '\n' ' ')sh tests/bench/scaling.sh\` (\`make bench-scaling\`), $start to $end;"
echo "build $build (at the start; the binaries: bin/ as it was then). Machine: $(uname -n), $(nproc --all) cores ($(grep -m1 'model name' /proc/cpuinfo | cut -d: -f2 | sed 's/^ //')),"
echo "$(awk '/MemTotal/ { printf "%.0f GB", $2 / 1048576 }' /proc/meminfo), shared with other users: load average $load0 before, $load1 after (1, 5, 15 min)."
echo "LAMMPS: ${lmp:-not run}$( [ -n "$lmp" ] && echo " $(dpkg-query -W -f '${Version}' lammps 2>/dev/null)")."
echo
echo "Packing: sf-init -n N -p $phi -b 20,20,20 -s 1 (a cube scaled with N, phi $phi at every N), at rest. Simple shear (Lees-Edwards),"
echo "shear rate $rate (St $rate), contact k 1e4, lubrication h_c 0.001 a, h_max 0.05 a, tangential terms with the pump, drag: the"
echo "presets' physics. One thread (-j 1, OMP_NUM_THREADS=1), every run under \`${nice:-no nice}\`. CPU = user + sys seconds"
echo "(/usr/bin/time); start-up removed by the difference of two run lengths; medians with [min, max] over $repeat interleaved"
echo "repeats (every N in every repeat; sf Verlet, LAMMPS, sf overdamped in turn for each N). Growth from the smallest N"
echo "and sf/LAMMPS are medians of per-repeat ratios, so slow changes of the machine's load cancel as far as they can."
echo
if [ "$do_v" = 1 ]; then
echo "## Verlet, against LAMMPS"
echo
echo "dt = 0.2 tau_lub = $dt for both codes, so $vsps steps per unit strain. Per run S steps, S = $vwork / N (at least $vmin);"
echo "cost = (CPU(S steps) - CPU(0 steps)) / (N S). LAMMPS: tests/bench/lammps/bench.in (gran/hooke + lubricate/poly, flaglog 1,"
echo "nve/sphere, fix deform) on the same packing (sf2data.py), same dt and S. sf/LAMMPS = LAMMPS's cost over sf's, the"
echo "median of the per-repeat ratios. Start-up share = CPU(0 steps) / CPU(S steps) of sf (the difference is the rest)."
echo "Peak RSS per particle: /usr/bin/time %M of the S-step run over N."
echo
echo "| N | box [a] | S | sf µs/particle-step | sf CPU s/particle/strain | sf relative to the smallest N | LAMMPS µs/particle-step | **sf/LAMMPS** | start-up share | RSS/particle sf, LAMMPS [kB] | load |"
echo "|---|---|---|---|---|---|---|---|---|---|---|"
awk -v v="$vsps" '{
    printf "| %s | %s | %s | %.3g [%.3g, %.3g] | %.3g [%.3g, %.3g] | %.2f [%.2f, %.2f] | %.3g [%.3g, %.3g] | **%.2f** [%.2f, %.2f] | %.2f | %.2f, %.2f | %s |\n",
        $1, $2, $3, $4 * 1e6, $5 * 1e6, $6 * 1e6, $4 * v, $5 * v, $6 * v, $26, $27, $28, $7 * 1e6, $8 * 1e6, $9 * 1e6, $10, $11, $12,
        $22, $19 / $1, $20 / $1, $25 }' "$work/rows"
echo
fi
if [ "$do_o" = 1 ]; then
echo "## Overdamped"
echo
echo "The integrator's defaults (heun, disp_max 0.08, dt_max 0.85 of the contact-relaxation limit, tolerance 1e-3, IC"
echo "preconditioner). Two runs from the same packing, strain $s1 and $s2; cost = (CPU($s2) - CPU($s1)) / (N x the strain between"
echo "their last frames), i.e. every N over the same window of its start-up from rest (the state, and so the CG iterations, are"
echo "those of the first strain units after sf-init: see the iterations column). Below $odwork particles each timing is k"
echo "back-to-back runs divided by k. Start-up share = CPU($s1) / CPU($s2). Peak RSS of the $s2 run over N."
echo
echo "| N | k | window steps, solves | CG it/solve | **CPU ms/particle/strain** | **relative to the smallest N** (per-repeat ratios) | start-up share | RSS/particle [kB] | load |"
echo "|---|---|---|---|---|---|---|---|---|"
awk '{
    printf "| %s | %s | %s, %s | %s | **%.3g** [%.3g, %.3g] | **%.2f** [%.2f, %.2f] | %.2f | %.2f | %s |\n",
        $1, $24, $16, $17, $18, $13 * 1e3, $14 * 1e3, $15 * 1e3, $29, $30, $31, $23, $21 / $1, $25 }' "$work/rows"
echo
fi
if [ -n "$base" ]; then
echo "## Against the baseline"
echo
echo "Baseline: the binaries in $base ($( "$base/sf-run" --version 2>/dev/null | head -n 1 )), measured in the same repeats right after the ones"
echo "above (sf Verlet, then the baseline's; sf overdamped, then the baseline's), same packings, same runs. Speed-up = baseline cost"
echo "over this build's, the median of the per-repeat ratios [min, max]."
echo
echo "| N | Verlet µs/particle-step: baseline, this | **Verlet speed-up** | sf/LAMMPS: baseline, this | overdamped ms/particle/strain: baseline, this | **overdamped speed-up** | overdamped growth from the smallest N: baseline, this |"
echo "|---|---|---|---|---|---|---|"
awk '{
    printf "| %s | %.3g, %.3g | **%.2f** [%.2f, %.2f] | %.2f, %.2f | %.3g, %.3g | **%.2f** [%.2f, %.2f] | %.2f, %.2f |\n",
        $1, $32 * 1e6, $4 * 1e6, $38, $39, $40, $44, $10, $35 * 1e3, $13 * 1e3, $41, $42, $43, $47, $29 }' "$work/rows"
echo
fi
echo "## Targets (issue 15 item 3)"
echo
awk -v do_v="$do_v" -v do_o="$do_o" -v lmp="$lmp" '
    NR == 1 { n0 = $1 } { if ($10 < rmin || NR == 1) { rmin = $10; rn = $1 } g = $29; if (g > gmax) { gmax = g; gn = $1 } nl = $1 }
    END {
        if (do_o == 1) printf "- Overdamped cost per particle grows by no more than 2x from N = %s to %s: %s (largest growth %.2fx, at N = %s).\n",
            n0, nl, (gmax <= 2 ? "**met**" : "**not met**"), gmax, gn
        if (do_v == 1 && lmp != "") printf "- Verlet at least 3x faster than LAMMPS at every N: %s (smallest median ratio %.2f, at N = %s).\n",
            (rmin >= 3 ? "**met**" : "**not met**"), rmin, rn
    }' "$work/rows"
} > "$out.tmp.$$"
mv "$out.tmp.$$" "$out"
mv "$out.rows.tmp.$$" "${out%.md}.tsv"
# the plot: cost per particle per strain, and memory per particle, against N
if command -v gnuplot >/dev/null 2>&1; then
    awk -v v="$vsps" '{ print $1, $4 * v, $5 * v, $6 * v, $7 * v, $8 * v, $9 * v, $13, $14, $15, $19 / $1, $20 / $1, $21 / $1 }' "$work/rows" > "$work/plot.dat"
    gnuplot -e "set terminal pngcairo size 1100,480; set output '$png';
        set multiplot layout 1,2 title 'sf-run cost against N (phi $phi, simple shear St $rate, 1 thread; median and [min, max])';
        set logscale xy; set xlabel 'N'; set key top left; set grid;
        set ylabel 'CPU s per particle per unit strain';
        plot '$work/plot.dat' using 1:2:3:4 with yerrorlines title 'sf Verlet', '' using 1:5:6:7 with yerrorlines title 'LAMMPS (Verlet, same dt)',
             '' using 1:8:9:10 with yerrorlines title 'sf overdamped';
        set ylabel 'peak RSS per particle [kB]'; unset logscale y; set yrange [0:*];
        plot '$work/plot.dat' using 1:11 with linespoints title 'sf Verlet', '' using 1:12 with linespoints title 'LAMMPS',
             '' using 1:13 with linespoints title 'sf overdamped';
        unset multiplot" || echo "scaling: gnuplot failed: no $png" >&2
else
    echo "scaling: no gnuplot: no $png" >&2
fi
echo "wrote $out" >&2
