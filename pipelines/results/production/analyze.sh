#!/bin/bash
# The production study's tables, fit, predictions and figures from the runs
# under /work/prod/out, with the tools and pipelines of /work/main (no
# simulation: SF_RUN and SF_INIT are 'false'). A Kolmogorov case whose
# realizations 3-4 are not done yet is binned from realizations 1-2 (its
# header says so), and make is told (-o) not to remake the missing runs.
set -e
cd /work/main
P=/work/prod/out
LYS=${LYS:-"50 100"}
M="make --no-print-directory SIZE=production OUT=$P SF_RUN=false SF_INIT=false NICE=nice"
old=""
for L in $LYS; do for p in 0.50 0.55 0.58 0.60 0.62; do
    d=$P/kol/L$L-phi$p
    if [ -f $d/r3.sf ] && [ -f $d/r4.sf ]; then n=4; else n=2; old="$old -o $d/r3.sf -o $d/r4.sf -o $d/r3.eq.sf -o $d/r4.eq.sf"; fi
    [ -f $d/r1.sf ] && [ -f $d/r2.sf ] || { echo "analyze: $d: realizations 1-2 missing" >&2; exit 1; }
    $M -f pipelines/kolmogorov.mk REALIZATIONS=$n KOL_LY_LIST=$L $P/kol/L$L-phi$p.tsv
done; done
echo "kol tables done; -o:$old"
$M -f pipelines/paper.mk KOL_LY_LIST="$LYS" $old tables figures
# the same simulations predicted otherwise, beside these
$M -f pipelines/validate.mk KOL_LY_LIST="$LYS" $old PRED_DIR=$P/val-parameter-bands MODEL_ERROR= validate
$M -f pipelines/validate.mk KOL_LY_LIST="$LYS" $old PRED_DIR=$P/val-relations PREDICT_FLAGS=--least-squares MODEL_ERROR= -k validate || true
mkdir -p $P/fit-paper && bin/sf-fit --law paper -o $P/fit-paper/paper.law
$M -f pipelines/validate.mk KOL_LY_LIST="$LYS" $old FIT_DIR=$P/fit-paper FIT_LAW=$P/fit-paper/paper.law \
   FIT_LAW_SOURCE="Bhowmik and Ness, published constants (not in this run)" PRED_DIR=$P/val-paper PREDICT_FLAGS=--least-squares \
   MODEL_ERROR= -k validate || true
echo "analyze: done"
