#!/usr/bin/env bash
# Installs every Debian package sapps needs. Idempotent, non-interactive.
set -euo pipefail
packages=(
  build-essential cmake ninja-build pkg-config
  libgtest-dev libgmock-dev libbenchmark-dev
  libeigen3-dev libfftw3-dev
  libtomlplusplus-dev libcli11-dev nlohmann-json3-dev
  libpng-dev zlib1g-dev
  libtorch-dev libgloo-dev libopenblas0-pthread
  libmujoco-dev libqhull-dev
  clang-14 libclang-rt-14-dev
  pybind11-dev python3-dev python3-numpy python3-matplotlib python3-optuna
  python3-cloudpickle python3-typing-extensions
  slurm-wlm munge
)
missing=()
for p in "${packages[@]}"; do
  dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
done
if [ ${#missing[@]} -eq 0 ]; then
  exit 0
fi
SUDO=""
[ "$(id -u)" -eq 0 ] || SUDO="sudo"
export DEBIAN_FRONTEND=noninteractive
$SUDO apt-get update -qq
$SUDO apt-get install -y -qq --no-install-recommends "${missing[@]}"
