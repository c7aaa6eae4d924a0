#!/bin/sh
# CHOLMOD (SuiteSparse) against sf's IC(0)-preconditioned CG on the same
# resistance matrices (RESULTS-cholmod.md; `make bench-cholmod`). Builds, in
# build/bench-cholmod/ (tests/bench/cholmod/bench.mk; nothing of the normal
# build is touched), an sf-run with the solve dump compiled in
# (-DSF_DUMP_SOLVES) and the bench program (tests/bench/cholmod/bench.c,
# linked with -lcholmod). Per case N:PHI: sf-init -n N -p PHI -s 1
# --shear-rate 0.01, pre-shear with the overdamped default
# (tests/bench/overdamped.sh's scene: simple shear St 0.01, contact k 1e4,
# full lubrication, drag) by the normal bin/sf-run, then CHOL_STEPS steps (two
# solves each, Heun) by the dump-enabled sf-run, every solve written to the
# case's dump/ directory, then the bench on that directory (bench.tsv). One
# thread (-j 1, OMP_NUM_THREADS=1), under nice. Needs libsuitesparse-dev
# (apt-get install libsuitesparse-dev); not part of make check, and CHOLMOD is
# no dependency of sf.
#
# Knobs (environment):
#   CHOL_CASES="800:0.60 800:0.62 3000:0.55 10000:0.55"
#   CHOL_PRESHEAR=0.3   CHOL_STEPS=20   CHOL_REPEAT=3 (bench -r: timings are medians of this many)
#   CHOL_KMAX=20   CHOL_BASES=0,10,20 (solves whose factor is reused for the next KMAX)
#   CHOL_WORK=DIR (default a new mktemp -d; dumps are large: about 300 bytes per block per solve)
#   CHOL_KEEP_DUMPS=1 (else each case's dump/ is removed after its bench)
#   CHOL_BENCH_ONLY=1 (the cases' kept dumps in CHOL_WORK, bench only)
#   CHOL_BLAS_DIR=DIR (run the bench with LD_LIBRARY_PATH=DIR, e.g. a libblas.so.3 of OpenBLAS
#     unpacked by dpkg -x; default: whatever the system's libblas.so.3 is)
#   CHOL_BENCH_ARGS="-s 8 -p" (more bench options: -s STRIDE the direct factorisations on every STRIDE-th
#     solve only, -p supernodal only; for N = 1e4, whose factorisations take seconds)
#   CHOL_TAG=NAME (the bench writes bench-NAME.tsv instead of bench.tsv)
#   CHOL_NICE="nice -n 5"
set -e
top=$(cd "$(dirname "$0")/../.." && pwd)
cd "$top"
nice=${CHOL_NICE-nice -n 5}
B=build/bench-cholmod
$nice make -s -f tests/bench/cholmod/bench.mk B=$B
work=${CHOL_WORK:-$(mktemp -d)}
mkdir -p "$work"
export OMP_NUM_THREADS=1
out=bench${CHOL_TAG:+-$CHOL_TAG}.tsv
echo "work: $work"
for c in ${CHOL_CASES:-800:0.60 800:0.62 3000:0.55 10000:0.55}; do
    n=${c%%:*} phi=${c#*:}
    d="$work/N$n-phi$phi"
    log="$d/log${CHOL_TAG:+-$CHOL_TAG}"
    mkdir -p "$d/dump"
    echo "case N $n phi $phi: $(date -u +%Y-%m-%dT%H:%M:%SZ) load $(cut -d' ' -f1-3 /proc/loadavg)" > "$log"
    if [ -z "${CHOL_BENCH_ONLY:-}" ]; then
        printf 'flow shear\n  shear_rate 0.01\nintegrator overdamped\n' > "$d/pre.scene"
        printf 'effect contact\n  stiffness 1e4\neffect lubrication\neffect lubrication_tangential\neffect drag\n' >> "$d/pre.scene"
        rm -f "$d"/dump/solve-*.bin
        [ -s "$d/pre.sf" ] || {
            bin/sf-init -q -n "$n" -p "$phi" -s 1 --shear-rate 0.01 -o "$d/init.sf"
            $nice bin/sf-run -q -j 1 --strain "${CHOL_PRESHEAR:-0.3}" "$d/pre.scene" < "$d/init.sf" > "$d/pre.sf"
        }
        SF_DUMP_DIR="$d/dump" $nice $B/sf-run -q -j 1 -n "${CHOL_STEPS:-20}" -i "$d/pre.sf" -o "$d/run.sf" "$d/pre.scene"
        echo "dumped: $(date -u +%H:%M:%SZ) load $(cut -d' ' -f1-3 /proc/loadavg)" >> "$log"
    fi
    echo "$(ls "$d/dump" | wc -l) solves, $(du -sh "$d/dump" | cut -f1)" >> "$log"
    LD_LIBRARY_PATH=${CHOL_BLAS_DIR:-$LD_LIBRARY_PATH} ldd $B/bench | grep -i "blas\|lapack\|cholmod" >> "$log"
    LD_LIBRARY_PATH=${CHOL_BLAS_DIR:-$LD_LIBRARY_PATH} \
        $nice $B/bench -r "${CHOL_REPEAT:-3}" -k "${CHOL_KMAX:-20}" -b "${CHOL_BASES:-0,10,20}" ${CHOL_BENCH_ARGS:-} "$d/dump" > "$d/$out"
    echo "bench done: $(date -u +%H:%M:%SZ) load $(cut -d' ' -f1-3 /proc/loadavg)" >> "$log"
    [ -n "${CHOL_KEEP_DUMPS:-}" ] || rm -rf "$d/dump"
    cat "$log"
done
/usr/bin/python3 tests/bench/cholmod/summary.py "$work"/N*-phi*/"$out"
