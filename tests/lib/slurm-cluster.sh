#!/bin/sh
# A private one-node Slurm cluster for a test: munged, slurmctld and slurmd
# with their own key, socket, ports, spool and state under DIR, so it touches
# no system configuration and can run beside another one.
#   slurm-cluster.sh start DIR    prints "export SLURM_CONF=DIR/slurm.conf" on
#                                 success; exit 77 with the reason if Slurm
#                                 cannot start here (not root, no daemons, ...)
#   slurm-cluster.sh stop DIR     ends the three daemons it started (by pid file)
set -u
cmd=$1 dir=$2
stop() {
    for p in slurmd slurmctld munged; do
        [ -f "$dir/$p.pid" ] && kill "$(cat "$dir/$p.pid")" 2>/dev/null
    done
    sleep 1
    for p in slurmd slurmctld munged; do
        [ -f "$dir/$p.pid" ] && kill -9 "$(cat "$dir/$p.pid")" 2>/dev/null
        rm -f "$dir/$p.pid"
    done
    return 0
}
skip() { echo "$*"; stop; exit 77; }
if [ "$cmd" = stop ]; then stop; exit 0; fi
[ "$(id -u)" = 0 ] || skip "Slurm needs root to start its daemons here"
for c in munged slurmctld slurmd srun sbatch scontrol sinfo; do
    command -v $c > /dev/null 2>&1 || skip "Slurm is not installed ($c absent; Debian: slurmctld slurmd slurm-client munge)"
done
mkdir -p "$dir/munge" "$dir/spool" "$dir/state" && chmod 700 "$dir/munge"
dd if=/dev/urandom of="$dir/munge/munge.key" bs=1 count=1024 2> /dev/null && chmod 400 "$dir/munge/munge.key"
munged --key-file="$dir/munge/munge.key" --socket="$dir/munge/munge.sock" --pid-file="$dir/munged.pid" \
    --log-file="$dir/munge/munged.log" --seed-file="$dir/munge/seed" --force 2> "$dir/munged.err" \
    || skip "munged does not start: $(tail -n 1 "$dir/munged.err")"
# free ports near a random base
base=$(( 20000 + $$ % 20000 ))
for try in 0 1 2 3 4 5 6 7 8 9; do
    p1=$(( base + 2 * try )); p2=$(( p1 + 1 ))
    command -v ss > /dev/null 2>&1 && ss -ltn | awk '{print $4}' | grep -q ":\($p1\|$p2\)\$" && continue
    break
done
host=$(hostname -s)
cpus=$(nproc)
mem=$(awk '/MemTotal/ {printf "%d", $2 / 1024 / 2}' /proc/meminfo)
cat > "$dir/slurm.conf" <<EOF
ClusterName=sftest
SlurmctldHost=$host(127.0.0.1)
SlurmctldPort=$p1
SlurmdPort=$p2
SlurmUser=root
SlurmdUser=root
AuthType=auth/munge
AuthInfo=socket=$dir/munge/munge.sock
CredType=cred/munge
MpiDefault=none
ProctrackType=proctrack/linuxproc
TaskPlugin=task/none
SelectType=select/cons_tres
SelectTypeParameters=CR_CPU
SchedulerType=sched/backfill
ReturnToService=2
StateSaveLocation=$dir/state
SlurmdSpoolDir=$dir/spool
SlurmctldPidFile=$dir/slurmctld.pid
SlurmdPidFile=$dir/slurmd.pid
SlurmctldLogFile=$dir/slurmctld.log
SlurmdLogFile=$dir/slurmd.log
JobCompType=jobcomp/none
AccountingStorageType=accounting_storage/none
MaxArraySize=1001
InactiveLimit=0
KillWait=5
MinJobAge=30
NodeName=$host NodeAddr=127.0.0.1 CPUs=$cpus RealMemory=$mem State=UNKNOWN
PartitionName=sf Nodes=$host Default=YES MaxTime=INFINITE State=UP OverSubscribe=NO
EOF
export SLURM_CONF="$dir/slurm.conf"
slurmctld -f "$SLURM_CONF" -i > "$dir/slurmctld.out" 2>&1 || skip "slurmctld does not start: $(tail -n 3 "$dir/slurmctld.out" "$dir/slurmctld.log" 2>/dev/null | tr '\n' ' ')"
slurmd -f "$SLURM_CONF" > "$dir/slurmd.out" 2>&1 || skip "slurmd does not start: $(tail -n 3 "$dir/slurmd.out" "$dir/slurmd.log" 2>/dev/null | tr '\n' ' ')"
for i in $(seq 1 60); do
    state=$(sinfo -h -o '%T' 2> /dev/null | head -n 1)
    case "$state" in idle*) echo "export SLURM_CONF=$SLURM_CONF"; exit 0 ;; esac
    sleep 0.5
done
skip "the Slurm node does not come up (state '${state:-none}'): $(tail -n 2 "$dir/slurmd.log" "$dir/slurmctld.log" 2>/dev/null | tr '\n' ' ')"
