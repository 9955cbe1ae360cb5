#!/usr/bin/env bash
# Installs every build and run dependency of Athletes from Debian 12 packages.
# Idempotent: packages already present are skipped, so a second run is quick.
set -euo pipefail

packages=(
  build-essential cmake ninja-build pkg-config git
  libtorch-dev            # libtorch 1.13 (CPU build on Debian)
  libyaml-cpp-dev         # config files
  libboost1.81-dev        # Boost.PFR (1.74's libboost-dev has no PFR)
  libspdlog-dev           # logging, compiled library
  catch2                  # tests (2.13)
  libcli11-dev            # the athletes command
  libopenblas-dev         # optimised BLAS: reference BLAS was ~4x slower here
  libjemalloc-dev         # allocator: the default one made large tensor work 15-20x slower
  gnuplot-nox             # learning-curve plots
  clang libclang-rt-14-dev  # the config fuzzer (libFuzzer; ATHLETES_FUZZ, fuzz/CMakeLists.txt)
  libmujoco-dev           # MuJoCo 2.2.2: InvertedPendulum-v4, Hopper-v4 (environments/mujoco)
  libcairo2-dev           # athletes render: classic-control pictures and captions
  libgif-dev              # athletes render: the animated GIF
  libosmesa6-dev          # athletes render: MuJoCo's renderer in an offscreen software OpenGL context
  libopenmpi-dev openmpi-bin  # athletes experiment under mpirun (ranks share the runs)
)

missing=()
for p in "${packages[@]}"; do
  dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
done

if [ ${#missing[@]} -eq 0 ]; then
  echo "setup: all ${#packages[@]} packages already installed"
  exit 0
fi

SUDO=""
[ "$(id -u)" -eq 0 ] || SUDO="sudo"
export DEBIAN_FRONTEND=noninteractive
echo "setup: installing ${missing[*]}"
$SUDO apt-get update -qq
$SUDO apt-get install -y -qq --no-install-recommends "${missing[@]}"
