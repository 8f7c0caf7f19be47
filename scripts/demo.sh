#!/usr/bin/env bash
# Quick start 1: build (installing what is needed) and run the main job on the embedded default.
set -euo pipefail
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
bash "$root/scripts/build.sh" sapps
exec "${SAPPS_BUILD_DIR:-$root/build}/sapps" demo "$@"
