#!/usr/bin/env bash
# Installs every Debian package the build, tests and tools need; idempotent.
# Runs apt-get update at most once, and only when something is missing.
set -euo pipefail

packages=(
  build-essential cmake pkg-config git
  libeigen3-dev liblua5.4-dev
  libantlr4-runtime-dev antlr4 default-jre-headless
  coinor-libipopt-dev
  libgtest-dev libgmock-dev libbenchmark-dev
  nlohmann-json3-dev libreadline-dev libssl-dev libcli11-dev
  libgeographiclib-dev
  libcivetweb-dev
  clang clang-format libclang-rt-14-dev
  libnlopt-cxx-dev libopenmpi-dev openmpi-bin
  python3
  nodejs
  chromium
)

missing=()
for p in "${packages[@]}"; do
  dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
done

# npm comes with nodejs from some sources (NodeSource) and as its own package in Debian.
command -v npm >/dev/null 2>&1 || dpkg-query -W -f='${Status}' npm 2>/dev/null |
  grep -q "install ok installed" || missing+=(npm)

if [ ${#missing[@]} -eq 0 ]; then
  echo "install-deps: all ${#packages[@]} packages present"
else
  echo "install-deps: installing ${missing[*]}"
  sudo_cmd=()
  [ "$(id -u)" -eq 0 ] || sudo_cmd=(sudo)
  export DEBIAN_FRONTEND=noninteractive
  "${sudo_cmd[@]}" apt-get update -qq
  "${sudo_cmd[@]}" apt-get install -y -qq --no-install-recommends "${missing[@]}"
fi

# The MAVLink peer test's independent implementation, node-mavlink (tests/mavlink/package.json,
# versions pinned by its package-lock.json), into tests/mavlink/node_modules (not committed).
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
if [ -d "$root/tests/mavlink/node_modules/node-mavlink" ]; then
  echo "install-deps: node-mavlink present"
else
  echo "install-deps: npm ci in tests/mavlink (node-mavlink)"
  npm ci --prefix "$root/tests/mavlink" --no-audit --no-fund
fi

# The web station's browser tests drive Debian's chromium (above) with puppeteer-core
# (tests/station/browser/package.json, pinned by its package-lock.json; it downloads no browser).
if [ -d "$root/tests/station/browser/node_modules/puppeteer-core" ]; then
  echo "install-deps: puppeteer-core present"
else
  echo "install-deps: npm ci in tests/station/browser (puppeteer-core)"
  npm ci --prefix "$root/tests/station/browser" --no-audit --no-fund
fi
