#!/usr/bin/env bash
# Installs what is missing, builds, and runs the main job on the embedded default scene.
set -euo pipefail
cd "$(dirname "$0")/.."
scripts/install-deps.sh
scripts/build.sh
build/stochz run --out out "$@"
