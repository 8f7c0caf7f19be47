#!/usr/bin/env bash
# Soak test: a 1 M-step AO training run with its resident memory sampled every epoch (flat within
# ±5 % after 11 warm-up epochs) and every loss finite (tools/soak.py). About an hour on 2 cores.
# The warm-up ends after the first checkpoint (epoch 10 at train.checkpoint_every_epochs = 10):
# LibTorch's archive writer keeps about 24 MB of buffers from its first save on (BENCHMARKS.md).
#   scripts/soak.sh [OUT_DIR] [extra `sapps train` arguments, e.g. --set train.total_steps=32000]
# Exit 0 when both hold; the figures are OUT_DIR/soak.json and the last line.
set -euo pipefail
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
out="${1:-$root/build/soak}"
shift || true
bash "$root/scripts/build.sh" sapps >/dev/null
if [ -e "$out" ]; then echo "{\"error\": \"$out exists: give a new folder\"}"; exit 2; fi
exec /usr/bin/python3 "$root/tools/soak.py" "${SAPPS_BUILD_DIR:-$root/build}/sapps" "$out" 11 0.05 -- \
  --config ao/v500/sapps --seed 0 --set train.total_steps=1000000 --set train.threads=2 --set train.learner_threads=2 "$@"
