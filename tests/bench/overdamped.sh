#!/bin/sh
# Benchmark of the overdamped integrator (issue 7): accuracy against cost.
# Simple shear at volume fraction PHI, Stokes number ST (= shear rate in sf
# units), full lubrication model, k = 1e4. One pre-shear with the overdamped
# integrator (its default setting) makes a checkpoint; every setting then runs
# the same strain window from that same checkpoint, so that differences between
# settings are systematic over the window (the trajectories stay correlated)
# rather than independent samples. Reference: heun, disp_max REF_DISP,
# tolerance REF_TOL. Verlet's cost per strain is its CPU per step (constant)
# times its steps per strain; its mu and P come from a short run
# (VERLET_STRAIN) with error bars. At each Stokes number in BENCH_COST_ST
# Verlet is also run for BENCH_COST_STEPS steps from the same checkpoint, for
# its cost only (the overdamped cost does not depend on St): one more
# speed-up column per value.
# Writes tests/bench/overdamped-N<N>-phi<PHI>.md (-St<ST> appended when ST is
# not 0.01), or BENCH_OUT; RESULTS-overdamped.md is the hand-written summary of
# those tables (never overwritten by this script).
#
# Knobs (environment), defaults are the reduced run; the full runs are listed
# with their commands in RESULTS-overdamped.md:
#   BENCH_N=200  BENCH_PHI=0.55  BENCH_ST=0.01
#   BENCH_PRESHEAR=0.3     overdamped pre-shear strain (default setting)
#   BENCH_START=FILE       use this checkpoint instead of pre-shearing
#   BENCH_STRAIN=0.1       measured strain window of every setting
#   BENCH_REF_STRAIN=      a shorter window for the reference (default BENCH_STRAIN);
#                          the paired errors then cover the reference's window only
#   BENCH_FRAMES=40        frames per window (the averages use all of them)
#   BENCH_VERLET_STRAIN=0.005
#   BENCH_COST_ST=""       e.g. "0.001": Verlet cost only at these Stokes numbers
#   BENCH_COST_STEPS=5000  steps of each of those cost runs
#   BENCH_COST_STRAIN=0.2  strain of the overdamped cost runs at those Stokes numbers
#   BENCH_SETTINGS="method:disp_max:tolerance:preconditioner[:dt_max[:key=value...]] ..." (see below;
#                          key=value: more integrator parameters, e.g. heun:0.08:1e-3:ic::contact_implicit=on;
#                          without dt_max the integrator's default: 0.85 of the
#                          stability limit, 0.401 here; the old default was 0.1)
#   BENCH_REPEAT=1         run every timed setting (not the reference) and each Verlet
#                          run this many times; the table gives the median CPU
#   REF_DISP=0.0005 REF_TOL=1e-6
#   BENCH_REUSE=1          keep the runs already in BENCH_WORK (add settings, rebuild the table)
#   BENCH_JOBS=2           settings run in parallel (CPU time is per process)
#   BENCH_THREADS=1        OpenMP threads per run
#   BENCH_BIN=DIR          binaries to run (a frozen copy of bin/; default bin/)
#   BENCH_BASE_BIN=DIR     baseline binaries (e.g. a build of an older commit): every
#                          setting (not the reference) runs with them too, interleaved
#                          with the new ones, as rows "SETTING @base"
# Timing is user+sys CPU seconds (wall time on a loaded machine is noise).
set -e
top=$(cd "$(dirname "$0")/../.." && pwd)
PATH="${BENCH_BIN:-$top/bin}:$PATH"   # BENCH_BIN: a frozen copy of bin/
export OMP_NUM_THREADS=${BENCH_THREADS:-1}
rheo="/usr/bin/python3 $top/tests/bench/overdamped_rheo.py"
work=${BENCH_WORK:-$(mktemp -d)}
mkdir -p "$work"
n=${BENCH_N:-200}
phi=${BENCH_PHI:-0.55}
st=${BENCH_ST:-0.01}
sfx=""; [ "$st" = 0.01 ] || sfx="-St$st"
out=${BENCH_OUT:-$top/tests/bench/overdamped-N$n-phi$phi$sfx.md}
win=${BENCH_STRAIN:-0.1}
nframes=${BENCH_FRAMES:-40}
jobs=${BENCH_JOBS:-2}
ref="heun:${REF_DISP:-0.0005}:${REF_TOL:-1e-6}:ic:0.1"
settings=${BENCH_SETTINGS:-"heun:0.08:1e-3:ic heun:0.04:1e-3:ic:0.3 heun:0.02:1e-3:ic:0.2 heun:0.01:1e-3:ic:0.1
heun:0.08:1e-3:block heun:0.08:1e-2:ic heun:0.08:1e-4:ic
euler:0.005:1e-3:ic:0.1 euler:0.002:1e-3:ic:0.1 euler:0.002:1e-4:ic:0.1 euler:0.01:1e-3:ic:0.3"}
repeat=${BENCH_REPEAT:-1}

# timed OUT.time COMMAND...: run COMMAND $repeat times (stdout, stdin as given),
# keep the run with the median user+sys CPU in OUT.time
timed() {
    o=$1; shift
    k=0
    while [ "$k" -lt "$repeat" ]; do
        /usr/bin/time -f '%U %S' -o "$o.$k" "$@"
        k=$((k + 1))
    done
    for f in "$o".[0-9]*; do awk -v f="$f" 'END { print $1 + $2, f }' "$f"; done | sort -g |
        awk -v m="$repeat" 'NR == int((m + 1) / 2) { print $2 }' | xargs -I{} cp {} "$o"
    for f in "$o".[0-9]*; do awk 'END { printf "%s ", $1 + $2 }' "$f"; done > "$o.all"
    rm -f "$o".[0-9]*
}

scene() { # integrator-lines [shear-rate]
    printf 'flow shear\n  shear_rate %s\n%b' "${2:-$st}" "$1"
    printf 'effect contact\n  stiffness 1e4\neffect lubrication\neffect lubrication_tangential\neffect drag\n'
}
cpu() { awk 'END { print $1 + $2 }' "$1"; }
hdr() { grep -a "^$2 " "$1" | tail -n 1 | cut -d' ' -f2; }

# the checkpoint
if [ -n "${BENCH_START:-}" ]; then
    start=$BENCH_START
else
    sf-init -q -n "$n" -p "$phi" -s 1 --shear-rate "$st" -o "$work/init.sf"
    scene 'integrator overdamped\n' > "$work/pre.scene"
    sf-run -q --strain "${BENCH_PRESHEAR:-0.3}" "$work/pre.scene" < "$work/init.sf" > "$work/pre.sf"
    start=$work/pre.sf
fi
load0=$(cut -d' ' -f1-3 /proc/loadavg)
t0=$(hdr "$start" time)
s0=$(hdr "$start" step)

# the sf-run of a list entry: SETTING@base runs the baseline binaries
sfrun() { case $1 in *@base) echo "$BENCH_BASE_BIN/sf-run" ;; *) echo sf-run ;; esac; }
# one setting: method:disp:tol:precond[@base] -> $work/<tag>.{scene,sf,time}
one() {
    tag=$(echo "$1" | tr ':@' '__')
    run=$(sfrun "$1")
    [ -n "${BENCH_REUSE:-}" ] && [ -s "$work/$tag.time" ] && return 0
    IFS=: read -r m d t p x more <<EOF
${1%@base}
EOF
    dtl=""; [ -n "$x" ] && dtl="  dt_max $x\n"
    # fields after dt_max: key=value integrator parameters (e.g. contact_implicit=on)
    for kv in $(echo "$more" | tr ':' ' '); do dtl="$dtl  ${kv%%=*} ${kv#*=}\n"; done
    scene "integrator overdamped\n  method $m\n  disp_max $d\n  tolerance $t\n  preconditioner $p\n$dtl  max_iterations 20000\n" \
        > "$work/$tag.scene"
    w=$win
    [ "$1" = "$ref" ] && w=${BENCH_REF_STRAIN:-$win}
    es=$(awk -v w="$w" -v f="$nframes" 'BEGIN { print w / f }')
    if [ "$1" = "$ref" ]; then
        /usr/bin/time -f '%U %S' -o "$work/$tag.time" \
            sf-run -q --strain "$w" --every-strain "$es" -i "$start" -o "$work/$tag.sf" "$work/$tag.scene"
    else
        timed "$work/$tag.time" $run -q --strain "$w" --every-strain "$es" -i "$start" -o "$work/$tag.sf" "$work/$tag.scene"
    fi
}
{
    echo "$ref"
    # @base: not for settings with key=value parameters (the baseline may not know them)
    for s in $settings; do echo "$s"; if [ -n "${BENCH_BASE_BIN:-}" ]; then case $s in *=*) ;; *) echo "$s@base" ;; esac; fi; done
} > "$work/list"
export work win nframes st ref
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
timed "$work/verlet.time" \
    sf-run -q --strain "$vs" -e "$(awk -v v="$vsteps" -v s="$vs" -v f="$nframes" 'BEGIN { print int(v * s / f) }')" \
    -i "$start" -o "$work/verlet.sf" "$work/verlet.scene"
vt=$(cpu "$work/verlet.time")
vstrain=$(awk -v a="$t0" -v b="$(hdr "$work/verlet.sf" time)" -v g="$st" 'BEGIN { printf "%.6g", (b - a) * g }')
vper=$(awk -v t="$vt" -v s="$vstrain" 'BEGIN { printf "%.4g", t / s }')
vsteps=$(awk -v a="$(hdr "$work/verlet.sf" step)" -v b="$s0" -v s="$vstrain" 'BEGIN { printf "%.0f", (a - b) / s }')
# Verlet at other Stokes numbers: cost per strain only
costcols=""
for cst in ${BENCH_COST_ST:-}; do
    scene 'integrator verlet\n' "$cst" > "$work/verlet-$cst.scene"
    [ -n "${BENCH_REUSE:-}" ] && [ -s "$work/verlet-$cst.time" ] ||
    timed "$work/verlet-$cst.time" \
        sf-run -q -n "${BENCH_COST_STEPS:-5000}" -i "$start" -o "$work/verlet-$cst.sf" "$work/verlet-$cst.scene"
    cs=$(awk -v a="$t0" -v b="$(hdr "$work/verlet-$cst.sf" time)" -v g="$cst" 'BEGIN { printf "%.6g", (b - a) * g }')
    cper=$(awk -v t="$(cpu "$work/verlet-$cst.time")" -v s="$cs" 'BEGIN { printf "%.4g", t / s }')
    csteps=$(awk -v a="$(hdr "$work/verlet-$cst.sf" step)" -v b="$s0" -v s="$cs" 'BEGIN { printf "%.0f", (a - b) / s }')
    costcols="$costcols $cst:$cper:$csteps"
    # the overdamped settings at this St too: their cost per strain depends on St
    # wherever dt_max (a time, from the contact stability) binds
    while read -r s; do
        [ "$s" = "$ref" ] && continue
        tag=$(echo "$s" | tr ':@' '__')
        sed "s/^  shear_rate .*/  shear_rate $cst/" "$work/$tag.scene" > "$work/$tag-St$cst.scene"
        [ -n "${BENCH_REUSE:-}" ] && [ -s "$work/$tag-St$cst.time" ] ||
        timed "$work/$tag-St$cst.time" \
            $(sfrun "$s") -q --strain "${BENCH_COST_STRAIN:-0.2}" -i "$start" -o "$work/$tag-St$cst.sf" "$work/$tag-St$cst.scene"
    done < "$work/list"
done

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
    echo "CPU = user+sys seconds per unit strain; with BENCH_REPEAT = $repeat the median run (range in brackets)."
    echo "Build: $(git -C "$top" describe --always --dirty 2>/dev/null || echo unknown), binaries from ${BENCH_BIN:-$top/bin}."
    if [ -n "${BENCH_BASE_BIN:-}" ]; then echo "Rows marked @base: the baseline binaries $BENCH_BASE_BIN ($(git -C "$BENCH_BASE_BIN/.." describe --always --dirty 2>/dev/null || echo unknown)), run interleaved with the others."; fi
    echo "Load average at the start: $load0; at the end: $(cut -d' ' -f1-3 /proc/loadavg). Machine: $(uname -n), $(getconf _NPROCESSORS_ONLN) cores."
    echo "Verlet: dt = 0.2 tau_lub, $vsteps steps per strain, cost measured over $vstrain strain (exact: constant per step)."
    [ "${BENCH_REF_STRAIN:-$win}" = "$win" ] || echo "The reference ran a shorter window, ${BENCH_REF_STRAIN} strain: the paired errors cover that window."
    [ -n "$costcols" ] && echo "At St = ${BENCH_COST_ST}: cost only, Verlet from ${BENCH_COST_STEPS:-5000} steps and every setting from ${BENCH_COST_STRAIN:-0.2} strain (same checkpoint); the column gives Verlet's CPU per strain over the setting's at that St, and the setting's CPU s per strain in brackets (it depends on St where dt_max binds)."
    echo
    hx="" hl=""
    for c in $costcols; do hx="$hx speed-up vs Verlet St ${c%%:*} |"; hl="$hl---|"; done
    echo "| setting (method disp_max tol precond) | CG it/solve | steps/strain | CPU s/strain | speed-up vs Verlet St $st |$hx mu | P/(eta gdot) | err mu | err P |"
    echo "|---|---|---|---|---|$hl---|---|---|---|"
    set -- $($rheo "$work/verlet.sf" 0)
    cx=""
    for c in $costcols; do cx="$cx - |"; done
    vspread=""
    [ -s "$work/verlet.time.all" ] && [ "$(wc -w < "$work/verlet.time.all")" -gt 1 ] &&
        vspread=" ($(tr ' ' '\n' < "$work/verlet.time.all" | awk -v s="$vstrain" 'NF { v = $1 / s; if (NR == 1 || v < lo) lo = v; if (v > hi) hi = v }
            END { printf "%.4g-%.4g", lo, hi }'))"
    echo "| verlet (St $st) | - | $vsteps | $vper$vspread | 1 |$cx $3 ± $4 | $5 ± $6 | $(awk -v a="$3" -v b="$rmu" 'BEGIN { printf "%+.1f%%", 100 * (a / b - 1) }') | $(awk -v a="$5" -v b="$rp" 'BEGIN { printf "%+.1f%%", 100 * (a / b - 1) }') |"
    for c in $costcols; do
        IFS=: read -r cst cper csteps <<EOF
$c
EOF
        row="| verlet (St $cst, cost only) | - | $csteps | $cper | - |"
        for d in $costcols; do [ "$d" = "$c" ] && row="$row 1 |" || row="$row - |"; done
        echo "$row - | - | - | - |"
    done
    while read -r s; do
        tag=$(echo "$s" | tr ':@' '__')
        f="$work/$tag.sf"
        ot=$(cpu "$work/$tag.time")
        strain=$(awk -v a="$t0" -v b="$(hdr "$f" time)" -v g="$st" 'BEGIN { printf "%.6g", (b - a) * g }')
        per=$(awk -v t="$ot" -v s="$strain" 'BEGIN { printf "%.3g", t / s }')
        spread=""
        [ -s "$work/$tag.time.all" ] && [ "$(wc -w < "$work/$tag.time.all")" -gt 1 ] &&
            spread=" ($(tr ' ' '\n' < "$work/$tag.time.all" | awk -v s="$strain" 'NF { v = $1 / s; if (NR == 1 || v < lo) lo = v; if (v > hi) hi = v }
                END { printf "%.3g-%.3g", lo, hi }'))"
        sps=$(awk -v a="$(hdr "$f" step)" -v b="$s0" -v s="$strain" 'BEGIN { printf "%.0f", (a - b) / s }')
        ips=$(awk -v a="$(hdr "$f" sf.run.solver_iterations_total)" -v b="$(hdr "$f" sf.run.solver_solves)" \
            'BEGIN { printf "%.1f", a / b }')
        up=$(awk -v a="$vper" -v b="$per" 'BEGIN { printf "%.0f", a / b }')
        cx=""
        for c in $costcols; do
            cst=${c%%:*}; c=${c#*:}
            cf="$work/$tag-St$cst"
            if [ "$s" != "$ref" ] && [ -s "$cf.sf" ]; then
                cstrain=$(awk -v a="$t0" -v b="$(hdr "$cf.sf" time)" -v g="$cst" 'BEGIN { printf "%.6g", (b - a) * g }')
                cx="$cx $(awk -v a="${c%%:*}" -v t="$(cpu "$cf.time")" -v s="$cstrain" 'BEGIN { printf "%.0f (%.3g s)", a / (t / s), t / s }') |"
            else
                cx="$cx - |"
            fi
        done
        set -- $($rheo "$f" 0)
        mu=$3 dmu=$4 p=$5 dp=$6
        set -- $($rheo "$f" 0 "$work/$(echo "$ref" | tr ':' '_').sf")
        em=$(awk -v a="$1" -v b="$2" 'BEGIN { printf "%+.2f ± %.2f%%", 100 * a, 100 * b }')
        ep=$(awk -v a="$3" -v b="$4" 'BEGIN { printf "%+.2f ± %.2f%%", 100 * a, 100 * b }')
        [ "$s" = "$ref" ] && em="ref" && ep="ref"
        set -- x x "$mu" "$dmu" "$p" "$dp"
        echo "| $(echo "$s" | tr ':' ' ') | $ips | $sps | $per$spread | $up |$cx $3 ± $4 | $5 ± $6 | $em | $ep |"
    done < "$work/list"
} > "$tmp"
mv "$tmp" "$out"
echo "wrote $out (work files in $work)"
