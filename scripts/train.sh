#!/usr/bin/env bash
# Installs, builds and runs the main job: `athletes train` on the default config.
# Arguments go to `athletes train` (a config, overrides, --run-dir, --seed, ...).
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/build.sh
exec "${BUILD_DIR:-build}/bin/athletes" train "$@"
