#!/usr/bin/env bash
# CTest's station browser tests: a node script of this folder (station_test.mjs,
# frame_time.mjs) driving Debian's chromium with puppeteer-core, installed by
# scripts/install-deps.sh (npm ci here). If puppeteer-core is missing it is installed now. No
# skip: without Node.js, puppeteer-core or a chromium that starts, the test fails, saying why.
# run_browser_test.sh SCRIPT.mjs ARGS...
set -uo pipefail
here="$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)"
if ! command -v node >/dev/null 2>&1; then
  echo "FAIL: Node.js is not installed (scripts/install-deps.sh installs nodejs)"
  exit 1
fi
if [ ! -d "$here/node_modules/puppeteer-core" ]; then
  echo "puppeteer-core missing: npm ci in $here"
  if ! npm ci --prefix "$here" --no-audit --no-fund; then
    echo "FAIL: puppeteer-core is not installed and npm could not install it; run scripts/install-deps.sh"
    exit 1
  fi
fi
script="$1"
shift
exec node "$here/$script" "$@"
