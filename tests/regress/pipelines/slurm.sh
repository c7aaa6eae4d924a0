# The pipelines through Slurm give the same tables as locally: a private
# one-node cluster (tests/lib/slurm-cluster.sh: munged, slurmctld, slurmd
# with their own key, ports and spool) runs the SIZE=tiny Kolmogorov study
# (2 realizations) with LAUNCH=slurm (srun per sf-init and sf-run, make -j2)
# and as a job array (pipelines/slurm.mk, sbatch --wait); both tables are
# byte-identical to the local run's. Skipped where Slurm cannot start.
set -e
export OMP_NUM_THREADS=1
cl=$PWD/cluster
mkdir -p "$cl"
set +e
out=$(sh "$SF_TOP/tests/lib/slurm-cluster.sh" start "$cl")
st=$?
set -e
if [ "$st" -eq 77 ]; then echo "$out"; exit 77; fi
[ "$st" -eq 0 ] || { echo "$out"; exit 1; }
eval "$out"
trap 'sh "$SF_TOP/tests/lib/slurm-cluster.sh" stop "$cl"' EXIT
knobs="SIZE=tiny REALIZATIONS=2 KOL_STRAIN=0.03 KOL_SKIP_STRAIN=0.01 QUIET=-q OUT=o"
for how in local slurm array; do
    mkdir $how
    case $how in
    local) (cd $how && make --no-print-directory -f "$SF_TOP/pipelines/kolmogorov.mk" $knobs -j2) > $how.log 2>&1 ;;
    slurm) (cd $how && make --no-print-directory -f "$SF_TOP/pipelines/kolmogorov.mk" $knobs LAUNCH=slurm -j2) > $how.log 2>&1 ;;
    array) (cd $how && make --no-print-directory -f "$SF_TOP/pipelines/slurm.mk" $knobs HOM_PHI_LIST= VAL_PHI_LIST= ARRAY_MAX=2 slurm-array &&
            make --no-print-directory -f "$SF_TOP/pipelines/kolmogorov.mk" $knobs) > $how.log 2>&1 ;;
    esac || { echo "$how failed:"; cat $how.log; for f in "$cl"/*.log array/o/slurm/*.log; do [ -f "$f" ] && tail -n 5 "$f"; done; exit 1; }
    [ -s $how/o/kol/L14-phi0.55.tsv ] || { echo "$how made no table"; cat $how.log; exit 1; }
done
grep -q 'slurm   2 runs as the job array 1-2%2' array.log
[ "$(ls array/o/slurm/task-*_*.log | wc -l)" -eq 2 ]
cmp local/o/kol/L14-phi0.55.tsv slurm/o/kol/L14-phi0.55.tsv
cmp local/o/kol/L14-phi0.55.tsv array/o/kol/L14-phi0.55.tsv
# the jobs really went through Slurm
sacct > /dev/null 2>&1 || true
grep -q 'sched: Allocate JobId=' "$cl/slurmctld.log" || grep -q '_slurm_rpc_submit_batch_job\|sched: _slurm_rpc_allocate_resources' "$cl/slurmctld.log"
# resubmitting with every run done submits nothing
(cd array && make --no-print-directory -f "$SF_TOP/pipelines/slurm.mk" $knobs HOM_PHI_LIST= VAL_PHI_LIST= slurm-array) | grep -q 'every run is done'
echo ok
