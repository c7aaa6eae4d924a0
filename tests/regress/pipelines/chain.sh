# The whole chain in seconds. First every tool in one shell pipe, then the
# make pipelines at SIZE=tiny (init, run, fluct, bin, fit with the paper-law
# fallback, predict, figures), then resumption: a second make runs nothing, and
# a deleted table is rebuilt without rerunning any simulation.
set -eu
export OMP_NUM_THREADS=1
# 1. one pipe
printf '%s\n' 'flow kolmogorov' '  amplitude 0.2' 'integrator verlet' '  dt_over_tau_lub 0.2' \
  'effect contact' '  stiffness 1e4' 'effect lubrication' 'effect lubrication_tangential' 'effect drag' > kol.scene
sf-init -q --phi 0.55 --box 7,14,7 --seed 3 --flow kolmogorov --amplitude 0.2 \
  | sf-run -q -j 1 -n 3000 --every 500 kol.scene \
  | sf-fluct -q | sf-bin -q -o pipe.tsv
sf-fit -q --law paper -o law.txt
sf-predict -q --law law.txt --least-squares --compare pipe.tsv -o pred.tsv
grep -q '^# compare_phi rms' pred.tsv
[ "$(tail -n +2 pipe.tsv | grep -vc '^#')" -eq 14 ]
# 2. the make chain
make --no-print-directory -C "$SF_TOP" -f pipelines/demo.mk SIZE=tiny OUT="$PWD/o" QUIET=-q > log1.txt 2>&1 || { cat log1.txt; exit 1; }
for f in hom/phi0.58.tsv kol/L14-phi0.55.tsv val/L14-phi0.55.tsv fit/law.txt fit/collapse.tsv \
         val/pred-L14-phi0.55.tsv val/comparison.tsv figures/fig1.png figures/fig2.png figures/fig3.png \
         figures/slice.png figures/last.lammpstrj; do
    [ -s "o/$f" ] || { echo "missing o/$f"; cat log1.txt; exit 1; }
done
[ "$(grep -c '^run ' log1.txt)" -eq 6 ]            # 3 cases x 2 realizations
grep -q 'figures in' log1.txt
[ "$(awk 'NR > 1 && !/^#/' o/val/comparison.tsv | wc -l)" -eq 1 ]
for f in o/figures/*.png; do [ "$(wc -c < $f)" -gt 20000 ]; done
# each run recorded its wall and CPU time
awk 'NF != 3 {exit 1}' o/kol/L14-phi0.55/r1.sf.time
# no temporary left behind
[ -z "$(find o -name '*.tmp')" ]
# 3. resume: nothing to do; a lost table is rebuilt from the trajectories only
make --no-print-directory -C "$SF_TOP" -f pipelines/demo.mk SIZE=tiny OUT="$PWD/o" QUIET=-q > log2.txt 2>&1
! grep -q '^run \|^bin \|^fit \|^figure ' log2.txt
rm o/kol/L14-phi0.55.tsv
make --no-print-directory -C "$SF_TOP" -f pipelines/demo.mk SIZE=tiny OUT="$PWD/o" QUIET=-q > log3.txt 2>&1
! grep -q '^run ' log3.txt
grep -q '^bin .*L14-phi0.55.tsv' log3.txt
# a changed knob reruns exactly the runs it affects (here: the shear scene)
make --no-print-directory -C "$SF_TOP" -f pipelines/homogeneous.mk SIZE=tiny OUT="$PWD/o" QUIET=-q STIFFNESS=2e4 > log4.txt 2>&1
[ "$(grep -c '^run ' log4.txt)" -eq 2 ]
grep -q 'hom/phi0.58/r1.sf' log4.txt
echo ok
