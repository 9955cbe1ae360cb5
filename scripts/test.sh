#!/usr/bin/env bash
# Installs, builds and runs the whole test suite from nothing. Extra arguments go to ctest
# (e.g. scripts/test.sh -R golden).
set -euo pipefail
cd "$(dirname "$0")/.."
start=$(date +%s)
bash scripts/build.sh
built=$(date +%s)
echo "build took $((built - start)) s"
ctest --test-dir "${BUILD_DIR:-build}" --output-on-failure --parallel "${JOBS:-$(nproc)}" --timeout 900 "$@"
echo "tests took $(( $(date +%s) - built )) s"
