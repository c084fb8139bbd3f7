#!/usr/bin/env bash
# Installs what is missing, builds, and runs the main job on its defaults.
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/install-deps.sh
cmake -S . -B build -G Ninja -DCMAKE_BUILD_TYPE=Release >/dev/null
cmake --build build --parallel 2 --target hapticsim
exec ./build/cli/hapticsim reproduce "$@"
