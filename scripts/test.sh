#!/usr/bin/env bash
# Quick start 2: build everything (installing what is needed) and run the whole test suite.
set -euo pipefail
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
bash "$root/scripts/build.sh"
cd "${SAPPS_BUILD_DIR:-$root/build}"
ctest --output-on-failure -j"$(nproc)" "$@"
