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
  clang clang-format libclang-rt-14-dev
  libnlopt-cxx-dev libopenmpi-dev openmpi-bin
  python3
)

missing=()
for p in "${packages[@]}"; do
  dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
done

if [ ${#missing[@]} -eq 0 ]; then
  echo "install-deps: all ${#packages[@]} packages present"
  exit 0
fi

echo "install-deps: installing ${missing[*]}"
sudo_cmd=()
[ "$(id -u)" -eq 0 ] || sudo_cmd=(sudo)
export DEBIAN_FRONTEND=noninteractive
"${sudo_cmd[@]}" apt-get update -qq
"${sudo_cmd[@]}" apt-get install -y -qq --no-install-recommends "${missing[@]}"
