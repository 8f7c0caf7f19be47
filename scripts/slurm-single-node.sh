#!/usr/bin/env bash
# A throwaway one-node Slurm cluster (Debian's slurm-wlm + munge) for testing sweeps' array jobs:
#   scripts/slurm-single-node.sh start DIR    # writes DIR/slurm.conf, starts slurmctld + slurmd; prints SLURM_CONF=...
#   scripts/slurm-single-node.sh stop DIR
# Needs root (the daemons run as root here). Ports 16817/16818 and a private munged (own key, socket,
# log and pid under DIR), so that neither a real cluster nor the machine's munge set-up is touched: a
# system munged may be absent, stopped, or refuse to start over a log file it does not own.
set -euo pipefail
cmd=${1:?start|stop}
dir=$(mkdir -p "${2:?DIR}" && cd "$2" && pwd)
if [ "$cmd" = stop ]; then
  pids=()
  for d in slurmd slurmctld munge/munged; do [ -f "$dir/$d.pid" ] && pids+=("$(cat "$dir/$d.pid")"); done
  [ ${#pids[@]} -gt 0 ] && kill "${pids[@]}" 2>/dev/null || true
  for _ in $(seq 1 50); do  # until they have exited (they write their state on the way out)
    alive=0
    for p in "${pids[@]}"; do kill -0 "$p" 2>/dev/null && alive=1; done
    [ $alive = 0 ] && break
    sleep 0.1
  done
  exit 0
fi
host=$(hostname -s)
mkdir -p "$dir/state" "$dir/spool" "$dir/log"
mkdir -m 700 -p "$dir/munge"
head -c 1024 /dev/urandom > "$dir/munge/munge.key"
chmod 400 "$dir/munge/munge.key"
socket="$dir/munge/munge.socket"
/usr/sbin/munged --force --socket="$socket" --key-file="$dir/munge/munge.key" \
  --log-file="$dir/munge/munged.log" --pid-file="$dir/munge/munged.pid" --seed-file="$dir/munge/munged.seed" \
  || { echo "munged did not start:" >&2; cat "$dir/munge/munged.log" >&2 2>/dev/null; exit 1; }
cat > "$dir/slurm.conf" <<EOC
ClusterName=sappstest
SlurmctldHost=$host(127.0.0.1)
SlurmctldPort=16817
SlurmdPort=16818
SlurmUser=root
AuthType=auth/munge
AuthInfo=socket=$socket
CredType=cred/munge
StateSaveLocation=$dir/state
SlurmdSpoolDir=$dir/spool
SlurmctldPidFile=$dir/slurmctld.pid
SlurmdPidFile=$dir/slurmd.pid
SlurmctldLogFile=$dir/log/slurmctld.log
SlurmdLogFile=$dir/log/slurmd.log
ProctrackType=proctrack/linuxproc
TaskPlugin=task/none
SelectType=select/cons_tres
SelectTypeParameters=CR_Core
ReturnToService=2
NodeName=$host NodeAddr=127.0.0.1 CPUs=$(nproc) RealMemory=1000 State=UNKNOWN
PartitionName=test Nodes=ALL Default=YES MaxTime=INFINITE State=UP
EOC
export SLURM_CONF="$dir/slurm.conf"
/usr/sbin/slurmctld
/usr/sbin/slurmd
for _ in $(seq 1 60); do
  if sinfo -h -o %T 2>/dev/null | grep -q idle; then echo "SLURM_CONF=$SLURM_CONF"; exit 0; fi
  sleep 0.5
done
echo "slurm did not come up in 30 s; logs in $dir/log" >&2
exit 1
