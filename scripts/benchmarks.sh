#!/usr/bin/env bash
# Runs the speed measurements of BENCHMARKS.md (Google Benchmark programs and `sapps bench env`).
set -euo pipefail
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
bash "$root/scripts/build.sh" sapps bench_env bench_readout bench_screens bench_shack_hartmann
b="${SAPPS_BUILD_DIR:-$root/build}"
# The machine kind first: figures of different CPU kinds are not comparable (BENCHMARKS.md).
l2="$(lscpu | awk -F: '/L2 cache/ {print $2}' | xargs)"
echo "# CPU: $(grep -m1 'model name' /proc/cpuinfo | cut -d: -f2- | xargs), $(nproc) cores, L2 ${l2:-not reported}"
echo "# $(date -u +%Y-%m-%dT%H:%MZ) $(uname -n) load: $(cut -d' ' -f1-3 /proc/loadavg)"
"$b/bench/bench_env" --benchmark_repetitions=3 --benchmark_report_aggregates_only=true
"$b/bench/bench_readout" --benchmark_repetitions=3 --benchmark_report_aggregates_only=true
for args in "thesis sim.precision=float32 atmosphere.velocity=50" "thesis sim.precision=float64 atmosphere.velocity=50" \
            "thesis sim.precision=float32 atmosphere.velocity=500" "physical atmosphere.velocity=50"; do
  set -- $args
  preset=$1; shift
  sets=()
  for s in "$@"; do sets+=(--set "$s"); done
  echo "sapps bench env --config $preset ${sets[*]}: $("$b/sapps" bench env --config "$preset" --steps 3000 "${sets[@]}" | tail -1)"
done
