#!/usr/bin/env bash
# Fuzzes the policy loader (deploy/policy_model.cpp, deploy/policy.cpp) with libFuzzer + ASan + UBSan.
#   scripts/fuzz-policy.sh SECONDS [WORK_DIR]     (e.g. 600 for the 10-minute run of BENCHMARKS.md)
# Exit code 0: no crash in SECONDS; otherwise libFuzzer's, with the crashing input in WORK_DIR.
set -euo pipefail
seconds=${1:?seconds}
root=$(cd "$(dirname "$0")/.." && pwd)
work=${2:-$root/build/fuzz}
cxx=$(command -v clang++-14 || command -v clang++)
mkdir -p "$work/corpus" "$work/crashes"
srcs=("$root/deploy/policy_model.cpp" "$root/deploy/policy.cpp" "$root/core/crc32c.cpp" "$root/core/atomic_file.cpp")
flags=(-std=c++20 -O1 -g -mavx2 -mfma -I"$root")
"$cxx" "${flags[@]}" "$root/fuzz/write_seeds.cpp" "${srcs[@]}" -o "$work/write_seeds"
"$work/write_seeds" "$work/corpus"
"$cxx" "${flags[@]}" -fsanitize=fuzzer,address,undefined -fno-sanitize-recover=undefined \
  -DFUZZING_BUILD_MODE_UNSAFE_FOR_PRODUCTION "$root/fuzz/fuzz_policy_file.cpp" "${srcs[@]}" -o "$work/fuzz_policy_file"
cd "$work"
./fuzz_policy_file -max_total_time="$seconds" -max_len=65536 -rss_limit_mb=2048 -timeout=10 \
  -artifact_prefix="$work/crashes/" corpus 2>&1 | tail -n 25
