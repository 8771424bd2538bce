#!/usr/bin/env bash
# A one-node Slurm cluster in a temporary directory (munge with a generated
# key, slurmctld and slurmd on this host, on their own ports), for the test
# of `dangerfield campaign --slurm` and for trying it by hand:
#   scripts/slurm_test_cluster.sh DIR            bring it up; prints what to export
#   scripts/slurm_test_cluster.sh --down DIR     take it down
# Needs root (slurmd runs the jobs as their user) and Debian's slurm-wlm and
# munge (make deps installs them). The daemons' logs are in DIR.
set -euo pipefail

if [ "${1:-}" = "--down" ]; then
  dir=$2
  for p in slurmd slurmctld munged; do
    [ -f "$dir/$p.pid" ] && kill "$(cat "$dir/$p.pid")" 2>/dev/null || true
  done
  sleep 1
  for p in slurmd slurmctld munged; do
    [ -f "$dir/$p.pid" ] && kill -9 "$(cat "$dir/$p.pid")" 2>/dev/null || true
  done
  exit 0
fi

dir=$(realpath -m "$1")
for b in munged mungekey slurmctld slurmd sinfo sbatch; do
  command -v "$b" >/dev/null || { echo "slurm_test_cluster: $b not found (make deps installs slurm-wlm and munge)" >&2; exit 2; }
done
[ "$(id -u)" -eq 0 ] || { echo "slurm_test_cluster: must run as root (slurmd)" >&2; exit 2; }
mkdir -p "$dir"/{munge,state,spool}
chmod 700 "$dir/munge"

# munge: a fresh key, its own socket.
mungekey --create --keyfile="$dir/munge/munge.key" --force
chmod 400 "$dir/munge/munge.key"
munged --key-file="$dir/munge/munge.key" --socket="$dir/munge/munge.sock" \
  --pid-file="$dir/munged.pid" --log-file="$dir/munged.log" --seed-file="$dir/munge/seed" \
  --force

host=$(hostname -s)
# Ports away from the defaults (6817/6818), so that a real cluster's daemons do not answer.
ctld_port=${DANGERFIELD_SLURMCTLD_PORT:-16817}
d_port=${DANGERFIELD_SLURMD_PORT:-16818}
cat > "$dir/slurm.conf" <<EOF
ClusterName=dangerfield-test
SlurmctldHost=$host
SlurmctldPort=$ctld_port
SlurmdPort=$d_port
SlurmUser=root
SlurmdUser=root
AuthType=auth/munge
CredType=cred/munge
AuthInfo=socket=$dir/munge/munge.sock
StateSaveLocation=$dir/state
SlurmdSpoolDir=$dir/spool
SlurmctldPidFile=$dir/slurmctld.pid
SlurmdPidFile=$dir/slurmd.pid
SlurmctldLogFile=$dir/slurmctld.log
SlurmdLogFile=$dir/slurmd.log
ProctrackType=proctrack/linuxproc
TaskPlugin=task/none
SelectType=select/cons_tres
SelectTypeParameters=CR_CPU
MpiDefault=none
ReturnToService=2
SchedulerType=sched/backfill
JobCompType=jobcomp/none
AccountingStorageType=accounting_storage/none
JobAcctGatherType=jobacct_gather/none
SlurmctldTimeout=30
SlurmdTimeout=30
NodeName=$host CPUs=$(nproc) State=UNKNOWN
PartitionName=test Nodes=ALL Default=YES MaxTime=INFINITE State=UP
EOF
export SLURM_CONF="$dir/slurm.conf"
slurmctld -f "$SLURM_CONF" -i
slurmd -f "$SLURM_CONF"
# Up when the node is idle.
for _ in $(seq 1 60); do
  if sinfo -h -o %T 2>/dev/null | grep -qx idle; then
    echo "slurm_test_cluster: up in $dir (node $host, $(nproc) CPUs); export SLURM_CONF=$SLURM_CONF"
    exit 0
  fi
  sleep 0.5
done
echo "slurm_test_cluster: the node did not come up; the logs:" >&2
tail -20 "$dir"/slurmctld.log "$dir"/slurmd.log >&2 || true
exit 1
