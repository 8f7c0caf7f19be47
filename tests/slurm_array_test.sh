#!/usr/bin/env bash
# A real two-task Slurm array of `sapps sweep --slurm` on a one-node cluster started here
# (scripts/slurm-single-node.sh). Exit 77 (skipped) without root or without Debian's slurm-wlm.
set -euo pipefail
sapps=${1:?sapps binary}
root=$(cd "$(dirname "$0")/.." && pwd)
if [ "$(id -u)" != 0 ] || ! command -v sbatch > /dev/null || ! command -v munged > /dev/null; then
  echo "skipped: needs root and slurm-wlm + munge"; exit 77
fi
work=$(mktemp -d /tmp/sapps-slurm-test.XXXXXX)
trap '"$root/scripts/slurm-single-node.sh" stop "$work/cluster"; rm -rf "$work" || true' EXIT
start=$(date +%s%N)
# Not inside eval: there a failed start would leave SLURM_CONF unset and the test would go on.
conf_line=$("$root/scripts/slurm-single-node.sh" start "$work/cluster" | tail -1)
case "$conf_line" in SLURM_CONF=/*) export "$conf_line" ;; *) echo "cluster did not start: $conf_line"; exit 1 ;; esac
echo "cluster up in $(( ($(date +%s%N) - start) / 1000000 )) ms"
"$sapps" sweep --config quadcopter/ppo --seeds 0-1 --set train.total_steps=10000 --out "$work/sweep" --slurm --cpus-per-task 1 > /dev/null
timeout 300 sbatch --wait "$work/sweep/sweep.sbatch"
for s in 0 1; do
  test -f "$work/sweep/base/s$s/result.json" || { echo "task $s wrote no result"; cat "$work"/sweep/slurm-*.out; exit 1; }
done
test "$(ls "$work"/sweep/slurm-*_0.out "$work"/sweep/slurm-*_1.out | wc -l)" = 2
"$sapps" report "$work/sweep" | tail -1 | grep -q '"n":2'
echo "ok: 2 array tasks ran through slurm"
