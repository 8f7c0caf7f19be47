#!/usr/bin/env bash
# Quick start 2: build everything (installing what is needed) and run the whole test suite.
#   scripts/test.sh [CTEST_ARGS...]
#   scripts/test.sh --sanitize [CTEST_ARGS...]
# --sanitize: the suites that do not load LibTorch (tests/CMakeLists.txt says which), built with
# ASan + UBSan into build-sanitize/ (SAPPS_SANITIZE_BUILD_DIR), and run there; any report fails the
# test that made it. The few of them that run the sapps binary run the normal build's (built first
# if missing). SAPPS_JOBS caps the build's parallel jobs.
set -euo pipefail
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
if [[ ${1:-} == --sanitize ]]; then
  shift
  bash "$root/scripts/install-deps.sh"
  build="${SAPPS_SANITIZE_BUILD_DIR:-$root/build-sanitize}"
  binary="${SAPPS_BUILD_DIR:-$root/build}/sapps"
  [[ -x $binary ]] || bash "$root/scripts/build.sh" sapps
  # float-cast-overflow is not in GCC's "undefined"; -O1 keeps the suite's run time near the normal one's.
  sanitize="-fsanitize=address,undefined,float-cast-overflow -fno-sanitize-recover=all -fno-omit-frame-pointer"
  cmake -S "$root" -B "$build" -G Ninja -DCMAKE_BUILD_TYPE=RelWithDebInfo -DCMAKE_CXX_FLAGS_RELWITHDEBINFO="-O1 -g" \
    -DCMAKE_CXX_FLAGS="$sanitize" -DCMAKE_EXE_LINKER_FLAGS="$sanitize" -DCMAKE_SHARED_LINKER_FLAGS="$sanitize" \
    -DSAPPS_SANITIZE=ON -DSAPPS_SANITIZE_BINARY="$binary" -DSAPPS_BUILD_BENCH=OFF -DSAPPS_BUILD_PYTHON=OFF >/dev/null
  ninja -C "$build" ${SAPPS_JOBS:+-j"$SAPPS_JOBS"} sanitize_tests
  cd "$build"
  export ASAN_OPTIONS="detect_stack_use_after_return=1:check_initialization_order=1:strict_init_order=1${ASAN_OPTIONS:+:$ASAN_OPTIONS}"
  export UBSAN_OPTIONS="print_stacktrace=1${UBSAN_OPTIONS:+:$UBSAN_OPTIONS}"
  ctest --output-on-failure -j"$(nproc)" "$@"
  exit
fi
bash "$root/scripts/build.sh"
cd "${SAPPS_BUILD_DIR:-$root/build}"
ctest --output-on-failure -j"$(nproc)" "$@"
