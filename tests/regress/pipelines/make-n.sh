# make -n of each pipeline names the targets it should build, for the default
# SIZE=small and for SIZE=paper, and builds nothing.
set -eu
M="make --no-print-directory -n -C $SF_TOP"
# homogeneous: one table per phi of the paper's range, two realizations each (small)
$M -f pipelines/homogeneous.mk OUT=o > hom.txt
for p in 0.48 0.55 0.63; do grep -q "o/hom/phi$p.tsv" hom.txt || { echo "homogeneous: no phi $p"; exit 1; }; done
grep -q 'o/hom/phi0.58/r2.sf' hom.txt
! grep -q 'o/hom/phi0.58/r3.sf' hom.txt
# two stages: equilibration (skip strain 1, its last frame only) then the sampled 3 strain units
grep -q 'sf-run .*--strain 1 --every-strain 0.02 --initial -i o/hom/phi0.58/r1.init.sf' hom.txt
grep -q 'sf-run .*--strain 3 --every-strain 0.02 -i o/hom/phi0.58/r1.eq.sf' hom.txt
grep -q 'integrator overdamped' hom.txt
grep -q 'sf-bin .*-n 1 ' hom.txt
# paper size: 6 realizations, phi to 0.64 (sf-init cannot pack 0.65 in 20^3 a)
$M -f pipelines/homogeneous.mk OUT=o SIZE=paper > homp.txt
grep -q 'o/hom/phi0.64/r6.sf' homp.txt
! grep -q 'o/hom/phi0.65/' homp.txt
grep -q 'box 20,20,20' homp.txt
# kolmogorov: every Ly x phi, trajectories and tables
$M -f pipelines/kolmogorov.mk OUT=o SIZE=paper > kol.txt
for L in 50 100 200; do for p in 0.50 0.63; do
    grep -q "o/kol/L$L-phi$p.tsv" kol.txt || { echo "kolmogorov: no L $L phi $p"; exit 1; }
done; done
grep -q 'o/kol/L200-phi0.60/r6.sf' kol.txt
grep -q 'box 20,200,20' kol.txt
# frames: (strain 40 - skip 20) / 0.04 = 500 configurations per realization
grep -q 'strain 20 to 40, frame every 0.04 strain' kol.txt
grep -q -- '--every-strain 0.04' kol.txt
# production: the paper's geometry, overdamped, 4 realizations, the two-harmonic case
$M -f pipelines/paper.mk OUT=o SIZE=production > prod.txt
grep -q 'o/kol/L100-phi0.62/r4.sf' prod.txt && ! grep -q 'o/kol/L100-phi0.62/r5.sf' prod.txt
grep -q 'o/hom/phi0.64/r4.sf' prod.txt
grep -q 'integrator overdamped' prod.txt
grep -q "modes 1:1,2:0.3" prod.txt
grep -q 'sf-init .*--flow harmonics --amplitude 0.0994718 --modes 1:1,2:0.3' prod.txt
grep -q 'o/val/harm-L100-phi0.57.tsv' prod.txt
# fit: the law and collapse from both sets
$M -f pipelines/fit.mk OUT=o > fit.txt
grep -q 'o/fit/law.txt' fit.txt
grep -q 'collapse.tsv' fit.txt
# validate: sin3 at 0.55 and 0.57, predicted and compared
$M -f pipelines/validate.mk OUT=o > val.txt
for p in 0.55 0.57; do grep -q "o/val/pred-L50-phi$p.tsv" val.txt; grep -q "sin3" val.txt; done
grep -q 'o/val/comparison.tsv' val.txt
# paper: everything, then the three figures
$M -f pipelines/paper.mk OUT=o > paper.txt
for f in hom/phi0.60.tsv kol/L50-phi0.55.tsv fit/law.txt val/comparison.tsv figures/fig1.png figures/fig2.png figures/fig3.png; do
    grep -q "o/$f" paper.txt || { echo "paper: no $f"; exit 1; }
done
# knobs reach the scene: integrator, dt, stiffness, h_c
$M -f pipelines/homogeneous.mk OUT=o HOM_PHI_LIST=0.6 STIFFNESS=3e4 H_C=0.002 INTEGRATOR=verlet DT_OVER_TAU=0.1 > knob.txt
grep -q "stiffness 3e4" knob.txt && grep -q "h_c 0.002" knob.txt && grep -q "dt_over_tau_lub 0.1" knob.txt
$M -f pipelines/homogeneous.mk OUT=o HOM_PHI_LIST=0.6 INTEGRATOR=overdamped > od.txt
grep -q "integrator overdamped" od.txt
# demo and accuracy name their products
$M -f pipelines/demo.mk OUT=o > demo.txt
grep -q 'o/figures/fig3.png' demo.txt
$M -f pipelines/accuracy.mk OUT=o > acc.txt
grep -q 'o/accuracy/accuracy.tsv' acc.txt
grep -q 'o/accuracy/pareto.png' acc.txt
# nothing was built
[ ! -e "$SF_TOP/o" ] || { echo "make -n created $SF_TOP/o"; exit 1; }
echo ok
