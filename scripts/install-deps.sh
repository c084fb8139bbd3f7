#!/usr/bin/env bash
# Installs every Debian package the project needs to build, test and run.
# Idempotent: packages already present are skipped, apt runs only when needed.
set -euo pipefail

packages=(
  build-essential cmake ninja-build pkg-config
  libeigen3-dev libboost1.81-dev libboost-url1.81-dev nlohmann-json3-dev libspdlog-dev
  libgtest-dev libgmock-dev libbenchmark-dev
  libzstd-dev zlib1g-dev
  python3 python3-yaml
  clang-14 libfuzzer-14-dev libclang-rt-14-dev
  chromium
)
# Node.js and npm: the machine's own where it has them (these machines carry Node 20),
# else Debian's (a bare Debian 12, such as the container's base).
command -v npm >/dev/null 2>&1 || packages+=(nodejs npm)

missing=()
for p in "${packages[@]}"; do
  dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
done

if [ "${#missing[@]}" -gt 0 ]; then
  echo "install-deps: installing ${missing[*]}" >&2
  sudo_cmd=""
  [ "$(id -u)" -eq 0 ] || sudo_cmd="sudo"
  export DEBIAN_FRONTEND=noninteractive
  $sudo_cmd apt-get update -q
  $sudo_cmd apt-get install -y -q --no-install-recommends "${missing[@]}"
fi

# --- Web dashboard: npm packages (uPlot, playwright-core) from package-lock.json, and
# uPlot copied into web/vendor/ (git-ignored) so the server serves it; Debian's
# chromium (above) runs the browser tests.
repo_root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
if command -v npm >/dev/null 2>&1; then
  # npm ci only when node_modules is missing or older than the lock file.
  stamp="$repo_root/node_modules/.package-lock.json"
  if [ ! -f "$stamp" ] || [ "$repo_root/package-lock.json" -nt "$stamp" ]; then
    echo "install-deps: npm ci" >&2
    (cd "$repo_root" && PLAYWRIGHT_SKIP_BROWSER_DOWNLOAD=1 npm ci --no-audit --no-fund)
  fi
  # Never downloads anything: copies node_modules/uplot/dist into web/vendor/.
  (cd "$repo_root" && node scripts/vendor-web.mjs)
else
  echo "install-deps: npm not found; the web dashboard and its browser test need Node.js 20 and npm" >&2
fi
