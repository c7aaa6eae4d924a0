#!/bin/sh
# Threads under load (make bench): sf-run's wall time with -j 1, with -j 2,
# with its default (threads from the runnable tasks in /proc/stat; OMP_WAIT_POLICY passive
# unless set) and with -j 2 and spinning threads (OMP_WAIT_POLICY=active, the
# old default), on the machine as it is ("idle") and under a synthetic
# background load of one busy process per core ("busy"), in one run,
# interleaved, SF_BENCH_REPEAT times (default 5); medians with their ranges and
# the ratio to -j 1 go to tests/bench/RESULTS-threads.md, with the load
# average each block saw. An overdamped Kolmogorov run, N ~ SF_BENCH_THREADS_N
# (default 3000), phi 0.55, SF_BENCH_THREADS_STRAIN strain (default 0.5).
# SF_BENCH_BASE_BIN=DIR: the same four with those (baseline) binaries too,
# interleaved with the new ones in every repeat, one more row per block.
# SF_BENCH_BIN=DIR: the binaries to measure (default bin/; a frozen copy
# keeps a rebuild from changing them mid-run).
set -e
top=$(cd "$(dirname "$0")/../.." && pwd)
bin=${SF_BENCH_BIN:-$top/bin}
base=${SF_BENCH_BASE_BIN:-}
repeat=${SF_BENCH_REPEAT:-5}
n=${SF_BENCH_THREADS_N:-3000}
strain=${SF_BENCH_THREADS_STRAIN:-0.5}
cores=$(getconf _NPROCESSORS_ONLN) # not nproc: it follows OMP_NUM_THREADS
work=$(mktemp -d)
bg=""
trap 'for p in $bg; do kill $p 2>/dev/null; done; rm -rf "$work"' EXIT
out="$top/tests/bench/RESULTS-threads.md"
Ly=$(awk -v n="$n" 'BEGIN {printf "%d", n * 7.84 / 0.55 / 400 + 0.5}')
amp=$(awk -v L="$Ly" 'BEGIN {printf "%.6g", 0.01 * L / 6.283185307}')
"$bin/sf-init" -q --phi 0.55 --box 20,"$Ly",20 --seed 1 --flow kolmogorov --amplitude "$amp" -o "$work/init.sf"
N=$("$bin/sf-bin" -q -n 1 "$work/init.sf" | awk -F'\t' 'NR == 1 {for (i = 1; i <= NF; i++) if ($i == "N") c = i; next} !/^#/ {printf "%d", $c; exit}')
scene="$top/pipelines/scenes/kolmogorov-overdamped.scene"
run() { # CFG [BIN]: wall seconds of one run, appended to $work/CFG (CFG-base with the baseline)
    b=$bin; c=$1
    [ -n "${2:-}" ] && b=$2 && c=$1-base
    case $1 in
        j1) set -- env -u OMP_NUM_THREADS -u OMP_WAIT_POLICY -u GOMP_SPINCOUNT "$b/sf-run" -j 1 ;;
        j2) set -- env -u OMP_NUM_THREADS -u OMP_WAIT_POLICY -u GOMP_SPINCOUNT "$b/sf-run" -j 2 ;;
        default) set -- env -u OMP_NUM_THREADS -u OMP_WAIT_POLICY -u GOMP_SPINCOUNT "$b/sf-run" ;;
        spin) set -- env -u OMP_NUM_THREADS -u GOMP_SPINCOUNT OMP_WAIT_POLICY=active "$b/sf-run" -j 2 ;;
    esac
    /usr/bin/time -f '%e' -o "$work/t" "$@" -q --strain "$strain" -i "$work/init.sf" "$scene" -o /dev/null >/dev/null 2>&1 \
        || echo NaN > "$work/t"
    printf '%s ' "$(cat "$work/t")" >> "$work/$c"
}
# median (the mean of the middle two for an even count), min, max
stats() { tr ' ' '\n' | grep -v '^$' | sort -g | awk '{a[NR] = $1} END {m = NR % 2 ? a[(NR + 1) / 2] : (a[NR / 2] + a[NR / 2 + 1]) / 2; printf "%s %s %s", m, a[1], a[NR]}'; }
{
    echo "# sf-run threads under load"
    echo
    echo "$(date -u +%Y-%m-%d), $(uname -n), $cores cores ($(grep -m1 'model name' /proc/cpuinfo | sed 's/.*: //')); N = $N, phi 0.55,"
    echo "Kolmogorov, overdamped, $strain strain; wall seconds, median [min, max] of $repeat, interleaved."
    echo "Command: sh tests/bench/threads.sh (make bench). busy: one busy-loop process per core beside the run."
    echo "Binaries: $bin ($(git -C "$top" describe --always --dirty 2>/dev/null || echo unknown))${base:+; baseline $base ($(git -C "$base/.." describe --always --dirty 2>/dev/null || echo unknown)), interleaved}."
    echo "The load average is the 1-minute one before and after each block (the machine is shared: other users' work is in it)."
    echo
    echo "| machine | build | load average | -j 1 | -j 2 | default | -j 2 spinning (OMP_WAIT_POLICY=active) | -j 1 / default | -j 1 / -j 2 |"
    echo "|---|---|---|---|---|---|---|---|---|"
} > "$out.tmp"
for load in idle busy; do
    if [ $load = busy ]; then
        i=0
        while [ $i -lt "$cores" ]; do sh -c 'while :; do :; done' & bg="$bg $!"; i=$((i + 1)); done
        sleep 5 # sf counts runnable tasks, not the load average: a moment is enough
    fi
    la0=$(cut -d' ' -f1 /proc/loadavg)
    for c in j1 j2 default spin; do : > "$work/$c"; : > "$work/$c-base"; done
    r=0
    while [ $r -lt "$repeat" ]; do
        for c in j1 j2 default spin; do
            run $c
            if [ -n "$base" ]; then run $c "$base"; fi
        done
        r=$((r + 1))
    done
    la1=$(cut -d' ' -f1 /proc/loadavg)
    for sfx in "" -base; do
        [ -z "$sfx" ] || [ -n "$base" ] || continue
        set -- $(stats < "$work/j1$sfx"); m1=$1; r1="[$2, $3]"
        set -- $(stats < "$work/j2$sfx"); m2=$1; r2="[$2, $3]"
        set -- $(stats < "$work/default$sfx"); md=$1; rd="[$2, $3]"
        set -- $(stats < "$work/spin$sfx"); ms=$1; rs="[$2, $3]"
        awk -v l="$load" -v b="${sfx:+baseline}" -v la="$la0-$la1" -v m1="$m1" -v m2="$m2" -v md="$md" -v ms="$ms" -v r1="$r1" -v r2="$r2" -v rd="$rd" -v rs="$rs" \
            'BEGIN {printf "| %s | %s | %s | %s %s | %s %s | %s %s | %s %s | %.2f | %.2f |\n", l, b == "" ? "new" : b, la, m1, r1, m2, r2, md, rd, ms, rs, m1 / md, m1 / m2}' >> "$out.tmp"
    done
    for p in $bg; do kill $p 2>/dev/null; done
    bg=""
done
mv "$out.tmp" "$out"
cat "$out"
