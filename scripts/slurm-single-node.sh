#!/usr/bin/env bash
# A throwaway one-node Slurm cluster (Debian's slurm-wlm + munge) for testing sweeps' array jobs:
#   scripts/slurm-single-node.sh start DIR    # writes DIR/slurm.conf, starts slurmctld + slurmd; prints SLURM_CONF=...
#   scripts/slurm-single-node.sh stop DIR
# Needs root (the daemons run as root here). Ports 16817/16818, so that a real cluster is not touched.
set -euo pipefail
cmd=${1:?start|stop}
dir=$(mkdir -p "${2:?DIR}" && cd "$2" && pwd)
if [ "$cmd" = stop ]; then
  pids=()
  for d in slurmd slurmctld; do [ -f "$dir/$d.pid" ] && pids+=("$(cat "$dir/$d.pid")"); done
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
mkdir -p "$dir/state" "$dir/spool" "$dir/log" /run/munge
chown munge:munge /run/munge 2>/dev/null || true
if ! pgrep -x munged > /dev/null; then
  if command -v runuser > /dev/null; then runuser -u munge -- /usr/sbin/munged; else /usr/sbin/munged --force; fi
fi
cat > "$dir/slurm.conf" <<EOC
ClusterName=sappstest
SlurmctldHost=$host
SlurmctldPort=16817
SlurmdPort=16818
SlurmUser=root
AuthType=auth/munge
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
NodeName=$host CPUs=$(nproc) RealMemory=1000 State=UNKNOWN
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
