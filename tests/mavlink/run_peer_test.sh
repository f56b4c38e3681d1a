#!/usr/bin/env bash
# CTest's mavlink_peer: tests/mavlink/peer_test.mjs with node-mavlink, installed by
# scripts/install-deps.sh (npm ci here). If it is missing, it is installed now; only if Node.js
# is absent or npm cannot install does the test skip (exit 77), saying why.
# run_peer_test.sh FMS_BINARY MISSION
set -uo pipefail
here="$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)"
if ! command -v node >/dev/null 2>&1; then
  echo "SKIP: Node.js is not installed (scripts/install-deps.sh installs nodejs)"
  exit 77
fi
if [ ! -d "$here/node_modules/node-mavlink" ]; then
  echo "node-mavlink missing: npm ci in $here"
  if ! npm ci --prefix "$here" --no-audit --no-fund; then
    echo "SKIP: node-mavlink is not installed and npm could not install it (offline?); run scripts/install-deps.sh"
    exit 77
  fi
fi
# FMS_NODE_TEST picks another script of this folder (CTest mavlink_signing: signing_test.mjs).
exec node "$here/${FMS_NODE_TEST:-peer_test.mjs}" "$@"
