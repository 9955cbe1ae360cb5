#!/usr/bin/env bash
# Sets up the machine (Debian packages) and builds Athletes in build/ (Release by default).
#   BUILD_TYPE=Debug scripts/build.sh      another build type
#   BUILD_DIR=out scripts/build.sh         another build folder
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/setup.sh
BUILD_DIR=${BUILD_DIR:-build}
GENERATOR=()
command -v ninja >/dev/null && GENERATOR=(-G Ninja)
cmake -S . -B "$BUILD_DIR" "${GENERATOR[@]}" -DCMAKE_BUILD_TYPE="${BUILD_TYPE:-Release}" ${CMAKE_ARGS:-}
cmake --build "$BUILD_DIR" --parallel "${JOBS:-$(nproc)}"
