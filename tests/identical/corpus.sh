#!/bin/sh
# The refactoring corpus: a fixed set of short runs of every tool (every
# scene, flow, integrator and effect; every output format; restarts; the
# fitting and prediction paths; bad input), written to OUT. Run it with the
# binaries of two commits and compare the folders (tests/identical/compare.sh):
# a refactoring that claims "outputs byte-identical" shows it this way.
#
#   sh tests/identical/corpus.sh BIN OUT     BIN: a bin/ folder (default bin)
#
# Tools are called by name with BIN first on PATH, so the history lines they
# write do not carry the folder; SF_HISTORY_TIME fixes their time stamp. One
# thread. Each command's stderr (first line) and exit code go to OUT/status.
# Takes about a minute.
set -u
top=$(cd "$(dirname "$0")/../.." && pwd)
bin=$(cd "${1:-$top/bin}" && pwd)
out=${2:-$top/build/identical}
rm -rf "$out" && mkdir -p "$out" || exit 1
out=$(cd "$out" && pwd)
export PATH="$bin:$PATH" SF_HISTORY_TIME=2000-01-01T00:00:00Z OMP_NUM_THREADS=1 OMP_WAIT_POLICY=passive
sc="$top/pipelines/scenes"
fx="$top/tests/fixtures"
law="$top/pipelines/results/production/law.txt"
cd "$out" || exit 1
n=0
# c NAME command...: run, keep stderr as NAME.err and the exit code in status
c() {
    name=$1; shift
    n=$((n + 1))
    "$@" > "$name.out" 2> "$name.err"
    echo "$name rc=$?" >> status
    [ -s "$name.out" ] || rm -f "$name.out"
    [ -s "$name.err" ] || rm -f "$name.err"
}

# sf-init: every flow, every format
c init-rest sf-init -q -p 0.55 -b 10,20,10 -s 3 -o rest.sf
c init-kol sf-init -q -p 0.58 -b 10,20,10 -s 3 --flow kolmogorov --amplitude 0.05 -o kol.sf
c init-shear sf-init -q -p 0.55 -b 10,10,10 -s 4 --shear-rate 0.01 -o shear.sf
c init-sin3 sf-init -q -p 0.55 -b 10,20,10 -s 5 --flow sin3 --amplitude 0.05 -o sin3.sf
c init-harm sf-init -q -p 0.55 -b 10,20,10 -s 6 --flow harmonics --amplitude 0.05 --modes 1:1,2:0.3:30 -o harm.sf
c init-h5 sf-init -q -n 200 -p 0.5 -s 7 -o init.h5
c init-dump sf-init -q -n 200 -p 0.5 -s 7 -o init.lammpstrj
c init-xyz sf-init -q -n 200 -p 0.5 -s 7 -o init.xyz
c init-gz sf-init -q -n 200 -p 0.5 -s 7 -z -o init.sf.gz
c init-bad sf-init --phi 0.9
c init-typo sf-init --phii 0.5
c init-missing sf-init -o nothing-init.sf -p
c init-flow sf-init --flow kolmogorov --shear-rate 1 -o nothing-init.sf

# sf-run: every scene, both integrators
for s in kolmogorov kolmogorov-squeeze kolmogorov-overdamped; do c run-$s sf-run -q -j 1 -n 40 -e 10 -i kol.sf "$sc/$s.scene" -o run-$s.sf; done
for s in shear shear-squeeze shear-overdamped; do c run-$s sf-run -q -j 1 -n 40 -e 10 -i shear.sf "$sc/$s.scene" -o run-$s.sf; done
for s in sin3 sin3-overdamped; do c run-$s sf-run -q -j 1 -n 40 -e 10 -i sin3.sf "$sc/$s.scene" -o run-$s.sf; done
cat > harm.scene <<EOF
flow harmonics
  amplitude 0.05
  modes 1:1,2:0.3:30
integrator overdamped
effect contact
effect lubrication
  h_c 0.002
effect lubrication_tangential
  pump off
effect drag
  radius small
EOF
c run-harm sf-run -q -j 1 -n 30 -e 10 --initial -i harm.sf harm.scene -o run-harm.sf
printf 'flow rest\nintegrator verlet\neffect contact\neffect drag\n' > rest.scene
c run-rest sf-run -q -j 1 -n 30 -i rest.sf rest.scene -o run-rest.sf
c run-strain sf-run -q -j 1 --strain 0.05 --every-strain 0.01 -i kol.sf "$sc/kolmogorov-overdamped.scene" -o run-strain.sf
c run-time sf-run -q -j 1 --time 0.02 --every-time 0.005 --dt 0.0002 --force -i shear.sf "$sc/shear.scene" -o run-time.sf
c run-h5 sf-run -q -j 1 -n 20 -e 5 -i init.h5 "$sc/shear-overdamped.scene" -o run.h5
c run-dump sf-run -q -j 1 -n 20 -e 5 -i kol.sf "$sc/kolmogorov-overdamped.scene" -o run.lammpstrj
c run-xyz sf-run -q -j 1 -n 20 -e 5 -i kol.sf "$sc/kolmogorov-overdamped.scene" -o run.xyz
# restarts: 20 + 20 steps against 40 (the frame carries its scene)
for s in kolmogorov kolmogorov-overdamped; do
    c run-$s-a sf-run -q -j 1 -n 20 -i kol.sf "$sc/$s.scene" -o half-$s.sf
    c run-$s-b sf-run -q -j 1 -n 20 -i half-$s.sf -o whole-$s.sf
    c run-$s-40 sf-run -q -j 1 -n 40 -i kol.sf "$sc/$s.scene" -o forty-$s.sf
done
# the table flow: a valid table; rows at both 0 and Ly; unsorted and out-of-range rows (issue 12: one strict reader)
awk 'BEGIN {for (i = 0; i < 20; i++) printf "%.17g %.17g\n", i, sin(6.283185307179586 * i / 20)}' > flow.txt
(cat flow.txt; echo "20 0") > flow-ends.txt
printf '0 0\n15 -1\n5 1\n' > flow-unsorted.txt
printf '0 0\n5 1\n15 -1\n25 0\n' > flow-outside.txt
for t in flow flow-ends flow-unsorted flow-outside; do
    printf 'flow table\n  file %s.txt\n  scale 0.05\nintegrator overdamped\neffect contact\neffect drag\n' $t > $t.scene
    c run-$t sf-run -q -j 1 -n 20 -e 10 -i kol.sf $t.scene -o run-$t.sf
done
c run-list sf-run --list-effects
# a run that blows up: the last good frame replayed from a checkpoint (issue 12 item 3 moved the loop)
printf 'flow shear\n  shear_rate 0.01\nintegrator verlet\neffect drag\n' > blow.scene
c init-blow sf-init -q -b 12,12,12 -p 0.1 -s 1 -o blow.sf
c run-nonfinite env SF_RUN_CHECKPOINT_SECONDS=0 sf-run -q -n 1000 -e 50 --dt 22 --force -i blow.sf blow.scene -o run-nonfinite.sf
c run-unstable sf-run -q -n 5 --dt 1 -i kol.sf "$sc/kolmogorov.scene"
c run-typo sf-run --stepz 3
printf 'flow kolmogorov\n  amplitude 0.1\nintegrator verlet\neffect contact\n  stifness 1e4\n' > typo.scene
c run-scene-typo sf-run -q -n 5 -i kol.sf typo.scene

# sf-fluct
c fluct sf-fluct -q run-kolmogorov-overdamped.sf -o fluct.sf
c fluct-3 sf-fluct -q -c 3 -x -e 0.5 run-kolmogorov.sf -o fluct3.sf
c fluct-h5 sf-fluct -q run.h5 -o fluct.h5
c fluct-typo sf-fluct --epsilom 1
c fluct-bad sf-fluct -c 2 --gzip=1 -o nothing-fluct.sf run-kolmogorov.sf
# a frame from sf-fluct into sf-run (sf-run drops the delta_u it does not compute), and on into sf-fluct
c run-fluct sh -c 'sf-run -v -j 1 -n 10 -i fluct3.sf -o run-fluct.sf 2>&1 | grep -v " steps in "'
c run-fluct-od sf-run -q -j 1 -n 10 -i fluct.sf -o run-fluct-od.sf
c fluct-again sf-fluct -q run-fluct.sf -o fluct-again.sf

# sf-bin: assignments, errors, formats, stale-field input
c bin-centre sf-bin -q -w 2 fluct.sf
c bin-volume sf-bin -q -n 5 --assign volume run-kolmogorov.sf
c bin-kernel sf-bin -q -n 4 --assign kernel --kernel gauss run-kolmogorov-overdamped.sf
c bin-real sf-bin -q -n 4 run-kolmogorov.sf run-kolmogorov-squeeze.sf run-kolmogorov-overdamped.sf
c bin-batch sf-bin -q -n 2 --errors batch --batches 4 run-strain.sf
c bin-shear sf-bin -q -n 2 run-shear-overdamped.sf
c bin-h5 sf-bin -q -n 4 --h5 prof.h5 -o prof.tsv run-sin3-overdamped.sf
c bin-dump sf-bin -q -n 4 run.lammpstrj
c bin-skip sf-bin -q -n 4 -s 1 --velocity-weight volume --drag-radius small run-harm.sf
# the drag's small radius is the smallest particle's: a dump whose radii are 0.8 and 1.12
awk '/^ITEM: ATOMS/ {atoms = 1; print; next} /^ITEM:/ {atoms = 0} atoms && NF > 3 {$3 = 0.8 * $3} {print}' run.lammpstrj > small.lammpstrj
c bin-drag-small sf-bin -q -n 4 --drag-radius small --scene "$sc/kolmogorov-overdamped.scene" small.lammpstrj
c bin-drag-own sf-bin -q -n 4 --drag-radius own --scene "$sc/kolmogorov-overdamped.scene" small.lammpstrj
c bin-typo sf-bin --blokcs 3
c bin-bad sf-bin --blocks -o nothing-bin.tsv
c bin-bad2 sf-bin --kernel gauss --batches 3 --errors realizations -o nothing-bin.tsv run-kolmogorov.sf

# sf-fit
c fit-exact sf-fit -q "$fx/fit/exact-hom.tsv" "$fx/fit/exact-inhom.tsv" -c collapse.tsv
c fit-hom sf-fit -q -f hom "$fx/fit/exact-hom.tsv"
c fit-boot sf-fit -q -b 20 --sigma bootstrap "$fx/fit/exact-hom.tsv" "$fx/fit/exact-inhom.tsv"
c fit-noisy sf-fit -q -f 1 "$fx/fit/noisy.tsv"
c fit-relations sf-fit -q --objective relations "$fx/fit/exact-hom.tsv" "$fx/fit/exact-inhom.tsv"
c fit-paper sf-fit --law paper
c fit-typo sf-fit --bootstap 3
c fit-bad sf-fit --fit 4,hom --sigma bootstrap -o nothing-fit.txt "$fx/fit/noisy.tsv"
c fit-law-operand sf-fit --law paper -o nothing-fit.txt "$fx/fit/noisy.tsv"

# sf-predict: both formulations, every forcing kind, bands, comparison
awk 'BEGIN {for (i = 0; i <= 40; i++) {y = 100 * i / 40; printf "%.17g %.17g\n", y, (i == 40 ? 0 : sin(6.283185307179586 * y / 100)^3)}}' > forcing.txt
c pred-sin sf-predict -q -L 100 -p 0.55 --least-squares
c pred-sin-law sf-predict -q -l "$law" -L 100 -p 0.55 --closure-form homogeneous
c pred-sin3 sf-predict -q -f sin3 -L 100 -p 0.57 -w 2
c pred-harm sf-predict -q -f 1:1,2:0.3 -L 100 -p 0.55 -w 4 --least-squares
c pred-table sf-predict -q -l "$law" --closure-form homogeneous -f forcing.txt -L 100 -p 0.55 -w 2
c pred-paper sf-predict -q --formulation paper -L 50 -p 0.55 --least-squares
c pred-paper-bands sf-predict -q -l fit-boot.out --formulation paper -L 50 -p 0.55 --least-squares --bands 10
c pred-quarter sf-predict -q -l "$law" --closure-form homogeneous --domain quarter -L 100 -p 0.55
c pred-hom sf-predict -q -l "$law" --closure-form homogeneous -f sin3 -L 100 -p 0.57 -w 4 --bands 20 --band-level 0.9 --model-error phi=0.005,J=0.2,mu=0.1
c pred-all sf-predict -q -L 100 -p 0.58 --all-solutions all.tsv --conditioning
c pred-cmp sf-predict -q -l "$law" --closure-form homogeneous --compare prof.tsv --comparison cmp.tsv
c pred-cmp-bands sf-predict -q -l "$law" --closure-form homogeneous --compare prof.tsv --comparison cmp-bands.tsv --bands 10 --model-error phi=0.005,J=0.2,mu=0.1
c pred-h5 sf-predict -q -l "$law" --closure-form homogeneous -L 100 -p 0.55 -o pred.h5
c pred-typo sf-predict --phii 0.5
for t in flow flow-ends flow-unsorted flow-outside; do c pred-$t sf-predict -q -f $t.txt -L 20 -p 0.55 --least-squares; done
printf '0 0\n5 1\n10 0\n15 -1\n20 0.5\n' > flow-aperiodic.txt
printf '0 0 1\n5 1\n' > flow-3col.txt
printf '0 0\n5 x\n' > flow-nan.txt
for t in flow-aperiodic flow-3col flow-nan; do c pred-$t sf-predict -q -f $t.txt -L 20 -p 0.55; done
c pred-bad-opts sf-predict --formulation paper --domain quarter --model-error psi=1 -o nothing-pred.tsv
c pred-bad sf-predict -L 100 -p 0.55 -w 3
echo "corpus: $n commands, outputs in $out" >&2
