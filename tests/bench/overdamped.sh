#!/bin/sh
# Benchmark of the overdamped integrator (issue 7): accuracy against cost.
# Simple shear at volume fraction PHI, Stokes number ST (= shear rate in sf
# units), full lubrication model, k = 1e4. One pre-shear with the overdamped
# integrator makes a checkpoint; every setting then runs the same strain window
# from that same checkpoint, so that differences between settings are
# systematic over the window (the trajectories stay correlated) rather than
# independent samples. Reference: heun, disp_max REF_DISP, tolerance REF_TOL.
# Verlet's cost per strain is its CPU per step (constant) times its steps per
# strain; its mu and P come from a short run (VERLET_STRAIN) with error bars.
# Writes tests/bench/RESULTS-overdamped.md (or BENCH_OUT).
#
# Knobs (environment), defaults are the reduced run; the full one in
# RESULTS-overdamped.md used BENCH_N=800 BENCH_PRESHEAR=1.5 BENCH_STRAIN=0.5
# BENCH_VERLET_STRAIN=0.05:
#   BENCH_N=200  BENCH_PHI=0.55  BENCH_ST=0.01
#   BENCH_PRESHEAR=0.3     overdamped pre-shear strain (euler, tol 1e-4)
#   BENCH_START=FILE       use this checkpoint instead of pre-shearing
#   BENCH_STRAIN=0.1       measured strain window of every setting
#   BENCH_FRAMES=40        frames per window (the averages use all of them)
#   BENCH_VERLET_STRAIN=0.005
#   BENCH_SETTINGS="method:disp_max:tolerance:preconditioner[:dt_max] ..." (see below;
#                          dt_max defaults to the scene's 0.1)
#   REF_DISP=0.0005 REF_TOL=1e-6
#   BENCH_REUSE=1          keep the runs already in BENCH_WORK (add settings, rebuild the table)
#   BENCH_JOBS=2           settings run in parallel (CPU time is per process)
#   BENCH_THREADS=1        OpenMP threads per run
# Timing is user+sys CPU seconds (wall time on a loaded machine is noise).
set -e
top=$(cd "$(dirname "$0")/../.." && pwd)
PATH="${BENCH_BIN:-$top/bin}:$PATH"   # BENCH_BIN: a frozen copy of bin/
export OMP_NUM_THREADS=${BENCH_THREADS:-1}
rheo="/usr/bin/python3 $top/tests/bench/overdamped_rheo.py"
work=${BENCH_WORK:-$(mktemp -d)}
mkdir -p "$work"
out=${BENCH_OUT:-$top/tests/bench/RESULTS-overdamped.md}
n=${BENCH_N:-200}
phi=${BENCH_PHI:-0.55}
st=${BENCH_ST:-0.01}
win=${BENCH_STRAIN:-0.1}
nframes=${BENCH_FRAMES:-40}
jobs=${BENCH_JOBS:-2}
ref="heun:${REF_DISP:-0.0005}:${REF_TOL:-1e-6}:ic"
settings=${BENCH_SETTINGS:-"euler:0.002:1e-6:block euler:0.002:1e-6:ic
euler:0.001:1e-4:ic euler:0.002:1e-4:ic euler:0.005:1e-4:ic euler:0.01:1e-4:ic
euler:0.001:1e-3:ic euler:0.002:1e-3:ic euler:0.005:1e-3:ic euler:0.01:1e-3:ic
euler:0.002:1e-2:ic euler:0.005:1e-2:ic euler:0.005:1e-2:block euler:0.01:1e-2:block
heun:0.002:1e-4:ic heun:0.005:1e-4:ic heun:0.005:1e-3:ic heun:0.01:1e-3:ic heun:0.01:1e-3:block
euler:0.01:1e-3:ic:0.3 euler:0.02:1e-3:ic:0.3 euler:0.01:1e-2:block:0.3 heun:0.01:1e-3:ic:0.3 heun:0.02:1e-3:ic:0.3"}

scene() { # integrator-lines
    printf 'flow shear\n  shear_rate %s\n%b' "$st" "$1"
    printf 'effect contact\n  stiffness 1e4\neffect lubrication\neffect lubrication_tangential\neffect drag\n'
}
cpu() { awk 'END { print $1 + $2 }' "$1"; }
hdr() { grep -a "^$2 " "$1" | tail -n 1 | cut -d' ' -f2; }

# the checkpoint
if [ -n "${BENCH_START:-}" ]; then
    start=$BENCH_START
else
    sf-init -q -n "$n" -p "$phi" -s 1 --shear-rate "$st" -o "$work/init.sf"
    scene 'integrator overdamped\n  method euler\n  tolerance 1e-4\n' > "$work/pre.scene"
    sf-run -q --strain "${BENCH_PRESHEAR:-0.3}" "$work/pre.scene" < "$work/init.sf" > "$work/pre.sf"
    start=$work/pre.sf
fi
t0=$(hdr "$start" time)
s0=$(hdr "$start" step)

# one setting: method:disp:tol:precond -> $work/<tag>.{scene,sf,time}
one() {
    tag=$(echo "$1" | tr ':' '_')
    [ -n "${BENCH_REUSE:-}" ] && [ -s "$work/$tag.time" ] && return 0
    IFS=: read -r m d t p x <<EOF
$1
EOF
    scene "integrator overdamped\n  method $m\n  disp_max $d\n  tolerance $t\n  preconditioner $p\n  dt_max ${x:-0.1}\n  max_iterations 20000\n" \
        > "$work/$tag.scene"
    # steps per frame from the disp_max estimate of steps per strain (adaptive dt)
    every=$(awk -v d="$d" -v w="$win" -v f="$nframes" 'BEGIN { e = int(4.8 / d * w / f); print e < 1 ? 1 : e }')
    /usr/bin/time -f '%U %S' -o "$work/$tag.time" \
        sf-run -q --strain "$win" -e "$every" "$work/$tag.scene" < "$start" > "$work/$tag.sf"
}
{
    echo "$ref"
    for s in $settings; do echo "$s"; done
} > "$work/list"
export work win nframes st
# run the list, $jobs at a time
i=0
while read -r s; do
    one "$s" &
    i=$((i + 1))
    [ $((i % jobs)) -eq 0 ] && wait
done < "$work/list"
wait

# Verlet: cost per step (constant) and mu, P over a short window
scene 'integrator verlet\n' > "$work/verlet.scene"
vs=${BENCH_VERLET_STRAIN:-0.005}
vsteps=$(awk -v s="$st" 'BEGIN { printf "%.0f", 1 / (s * 0.2 * 4 / 9 * 1e-3) }')
[ -n "${BENCH_REUSE:-}" ] && [ -s "$work/verlet.time" ] ||
/usr/bin/time -f '%U %S' -o "$work/verlet.time" \
    sf-run -q --strain "$vs" -e "$(awk -v v="$vsteps" -v s="$vs" -v f="$nframes" 'BEGIN { print int(v * s / f) }')" \
    "$work/verlet.scene" < "$start" > "$work/verlet.sf"
vt=$(cpu "$work/verlet.time")
vper=$(awk -v t="$vt" -v s="$vs" 'BEGIN { printf "%.4g", t / s }')

set -- $($rheo "$work/$(echo "$ref" | tr ':' '_').sf" 0)
rmu=$3 rp=$5
tmp="$out.tmp"
{
    echo "# Overdamped integrator: accuracy against cost"
    echo
    echo "Generated by tests/bench/overdamped.sh on $(date -u +%Y-%m-%dT%H:%M:%SZ): N = $n, phi = $phi, St = $st,"
    echo "full lubrication model (squeeze + tangential + rotation), k = 1e4, OMP_NUM_THREADS=$OMP_NUM_THREADS."
    echo "Every setting runs the same strain window of $win from one checkpoint ($(hdr "$start" step) steps, pre-sheared);"
    echo "mu = |sigma_xy|/P and P/(eta gdot) are averaged over the window's frames (± from 4 blocks)."
    echo "Error = relative difference from the reference ($ref), paired: the reference interpolated to the"
    echo "setting's frame times, ± from 4 blocks of the frame-by-frame difference (overdamped_rheo.py FILE 0 REF)."
    echo "CPU = user+sys seconds per unit strain."
    echo "Verlet: dt = 0.2 tau_lub, $vsteps steps per strain, cost measured over $vs strain (exact: constant per step)."
    echo
    echo "| setting (method disp_max tol precond) | CG it/solve | steps/strain | CPU s/strain | speed-up vs Verlet | mu | P/(eta gdot) | err mu | err P |"
    echo "|---|---|---|---|---|---|---|---|---|"
    set -- $($rheo "$work/verlet.sf" 0)
    echo "| verlet (St $st) | - | $vsteps | $vper | 1 | $3 ± $4 | $5 ± $6 | $(awk -v a="$3" -v b="$rmu" 'BEGIN { printf "%+.1f%%", 100 * (a / b - 1) }') | $(awk -v a="$5" -v b="$rp" 'BEGIN { printf "%+.1f%%", 100 * (a / b - 1) }') |"
    while read -r s; do
        tag=$(echo "$s" | tr ':' '_')
        f="$work/$tag.sf"
        ot=$(cpu "$work/$tag.time")
        strain=$(awk -v a="$t0" -v b="$(hdr "$f" time)" -v g="$st" 'BEGIN { printf "%.6g", (b - a) * g }')
        per=$(awk -v t="$ot" -v s="$strain" 'BEGIN { printf "%.3g", t / s }')
        sps=$(awk -v a="$(hdr "$f" step)" -v b="$s0" -v s="$strain" 'BEGIN { printf "%.0f", (a - b) / s }')
        ips=$(awk -v a="$(hdr "$f" sf.run.solver_iterations_total)" -v b="$(hdr "$f" sf.run.solver_solves)" \
            'BEGIN { printf "%.1f", a / b }')
        up=$(awk -v a="$vper" -v b="$per" 'BEGIN { printf "%.0f", a / b }')
        set -- $($rheo "$f" 0)
        mu=$3 dmu=$4 p=$5 dp=$6
        set -- $($rheo "$f" 0 "$work/$(echo "$ref" | tr ':' '_').sf")
        em=$(awk -v a="$1" -v b="$2" 'BEGIN { printf "%+.2f ± %.2f%%", 100 * a, 100 * b }')
        ep=$(awk -v a="$3" -v b="$4" 'BEGIN { printf "%+.2f ± %.2f%%", 100 * a, 100 * b }')
        [ "$s" = "$ref" ] && em="ref" && ep="ref"
        set -- x x "$mu" "$dmu" "$p" "$dp"
        echo "| $(echo "$s" | tr ':' ' ') | $ips | $sps | $per | $up | $3 ± $4 | $5 ± $6 | $em | $ep |"
    done < "$work/list"
} > "$tmp"
mv "$tmp" "$out"
echo "wrote $out (work files in $work)"
