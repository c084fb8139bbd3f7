#!/usr/bin/env bash
# Installs what is missing, builds, and starts the experiment server on its defaults
# (config/server.json: 127.0.0.1:8080). Extra arguments go to haptic-server, e.g.
# --port 9000 or --token SECRET. The batch reproduction is: ./build/cli/hapticsim reproduce
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/install-deps.sh
cmake -S . -B build -G Ninja -DCMAKE_BUILD_TYPE=Release >/dev/null
cmake --build build --parallel 2 --target haptic-server
echo "haptic-server: open the URL printed below (Ctrl-C stops it and flushes recordings to recordings/)"
exec ./build/server/haptic-server --config config/server.json "$@"
