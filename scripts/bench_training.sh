#!/usr/bin/env bash
# The training-speed figures of BENCHMARKS.md ("Training speed"), in one go, ~15 min on 2 cores:
# the single-core SGEMM anchor, one gradient step per method with 1 and 2 learner threads, a 10-epoch
# PPO+SAPPS run at 50 m/s on both cores, LipsNet-G/-L against PPO+SAPPS at 500 m/s (same length, one
# after the other), and HalfCheetah PPO for 1 M steps. Run it on an otherwise idle machine.
#   scripts/bench_training.sh [OUT_DIR]     (default /tmp/sapps_bench_training; runs are written there)
set -euo pipefail
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
b="${SAPPS_BUILD_DIR:-$root/build}"
out="${1:-/tmp/sapps_bench_training}"
bash "$root/scripts/build.sh" sapps bench_learner >/dev/null
rm -rf "$out" && mkdir -p "$out"
# The machine kind first: figures of different CPU kinds are not comparable (BENCHMARKS.md).
l2="$(lscpu | awk -F: '/L2 cache/ {print $2}' | xargs)"
echo "# CPU: $(grep -m1 'model name' /proc/cpuinfo | cut -d: -f2- | xargs), $(nproc) cores, L2 ${l2:-not reported}"
echo "# $(date -u +%Y-%m-%dT%H:%MZ) commit $(git -C "$root" rev-parse --short HEAD) load: $(cut -d' ' -f1-3 /proc/loadavg)"
# The bench has no mallopt of its own: these set what `sapps` sets at start-up.
export MALLOC_MMAP_THRESHOLD_=67108864 MALLOC_TRIM_THRESHOLD_=268435456
"$b/bench/bench_learner" --benchmark_filter='SgemmPeak|LearnerGradientStep' 2>/dev/null | grep -E '^BM_'

run() {  # name, then sapps train arguments; prints the run's wall time and rate from its result.json
  local name=$1
  shift
  "$b/sapps" train --seed 0 --out "$out/$name" "$@" >/dev/null
  /usr/bin/python3 -c "import json,sys; r=json.load(open(sys.argv[1])); print(f\"{sys.argv[2]}: {r['steps']} steps in {r['wall_s']:.1f} s = {r['steps_per_s']:.1f} env steps/s\")" \
    "$out/$name/result.json" "$name"
}
both=(--set train.threads=2 --set train.learner_threads=2)
run v50_sapps_10_epochs --config ao/v50/sapps --set train.total_steps=32000 "${both[@]}"
for m in sapps lipsnet_g lipsnet_l; do
  run "v500_${m}_2_epochs" --config "ao/v500/$m" --set train.total_steps=6400 "${both[@]}"
done
run halfcheetah_ppo_1m --config mujoco/halfcheetah/ppo --set train.total_steps=1000000
