#!/usr/bin/env bash
# Fuzzes one of sapps's loaders with libFuzzer + ASan + UBSan (clang 14, from scripts/install-deps.sh).
#   scripts/fuzz.sh TARGET SECONDS [WORK_DIR]   fuzz TARGET for SECONDS (600: the runs of BENCHMARKS.md)
#   scripts/fuzz.sh --list                      the targets, one a line (CTest smoke-tests each)
# WORK_DIR (default build/fuzz/TARGET) keeps the corpus between runs; a crashing input is written to
# WORK_DIR/crashes/. Exit code 0: no finding in SECONDS; otherwise libFuzzer's.
#
# Target NAME is fuzz/fuzz_NAME.cpp, its starting corpus written by fuzz/seeds_NAME.cpp, both built
# with the sources on NAME's line below, and fuzz/NAME.dict if there (tokens for the mutations):
# adding a target is adding its line.
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)

config="core/config_registry.cpp envs/ao/ao_config_io.cpp envs/mujoco/mujoco_config.cpp envs/mujoco/mujoco_config_io.cpp"
config+=" envs/quadcopter/quadcopter_config_io.cpp envs/toy/toy_config_io.cpp exp/train_config_io.cpp"
config+=" exp/task_config_list.cpp $(cd "$root" && echo exp/tasks/*_config.cpp)"
# NAME | the sources it tests | largest input in bytes
targets=(
  "policy_file  | deploy/policy_model.cpp deploy/policy.cpp core/crc32c.cpp core/atomic_file.cpp | 65536"
  "npy          | core/npy.cpp core/atomic_file.cpp                                             | 65536"
  "ao_config    | $config                                                                       | 65536"
  "train_config | $config                                                                       | 65536"
  "plant_reply  | envs/plant/plant_env.cpp envs/plant/plant_link.cpp envs/env.cpp                            | 16384"
  "checkpoint   | core/zip_verify.cpp core/atomic_file.cpp                                      | 65536"
  "teacher_dataset | rl/teacher_dataset.cpp core/crc32c.cpp core/atomic_file.cpp                  | 65536"
)
field() { echo "$1" | cut -d'|' -f"$2" | xargs; }

if [[ ${1:-} == --list ]]; then
  for t in "${targets[@]}"; do field "$t" 1; done
  exit 0
fi
name=${1:?target (scripts/fuzz.sh --list)}
seconds=${2:?seconds}
line=
for t in "${targets[@]}"; do [[ $(field "$t" 1) == "$name" ]] && line=$t; done
[[ -n $line ]] || { echo "unknown fuzz target '$name'; targets: $("$0" --list | xargs)" >&2; exit 2; }
read -r -a srcs <<<"$(field "$line" 2)"
srcs=("${srcs[@]/#/$root/}")
max_len=$(field "$line" 3)
work=${3:-$root/build/fuzz/$name}
cxx=$(command -v clang++-14 || command -v clang++)
mkdir -p "$work/corpus" "$work/crashes"

# toml++ is Debian's shared library, as sapps links it: compiled into the target, its 3.3.0 headers
# reach a TOML_UNREACHABLE on non-ASCII input (upstream issues 190, 295) that UBSan stops at, while
# the library build sapps runs returns a parse error there.
flags=(-std=c++20 -g -mavx2 -mfma -I"$root" $(pkg-config --cflags tomlplusplus)
       -DSAPPS_CONFIG_DIR="\"$root/configs\"" -DSAPPS_MUJOCO_MODEL_DIR="\"$root/models/mujoco\"")
libs=(-Wl,--as-needed $(pkg-config --libs tomlplusplus) -lz)
"$cxx" "${flags[@]}" -O0 "$root/fuzz/seeds_$name.cpp" "${srcs[@]}" "${libs[@]}" -o "$work/seeds_$name"
"$work/seeds_$name" "$work/corpus"
# With FUZZING_BUILD_MODE_UNSAFE_FOR_PRODUCTION checksums are computed but a mismatch is ignored, so
# that mutations reach the checks behind them.
"$cxx" "${flags[@]}" -O1 -fsanitize=fuzzer,address,undefined -fno-sanitize-recover=undefined \
  -DFUZZING_BUILD_MODE_UNSAFE_FOR_PRODUCTION "$root/fuzz/fuzz_$name.cpp" "${srcs[@]}" "${libs[@]}" -o "$work/fuzz_$name"
dict=()
[[ -f $root/fuzz/$name.dict ]] && dict=(-dict="$root/fuzz/$name.dict")
cd "$work"
"./fuzz_$name" -max_total_time="$seconds" -max_len="$max_len" -rss_limit_mb=2048 -timeout=10 "${dict[@]}" \
  -print_final_stats=1 -artifact_prefix="$work/crashes/" corpus 2>&1 |
  awk '/^###### Recommended dictionary/ {skip = 1} !skip {print} /^###### End of recommended/ {skip = 0}' | tail -n 25
