#!/usr/bin/env bash
# The README's second command: install what is missing, build everything, run the whole test
# suite. .ci/run runs exactly this. BUILD_DIR and JOBS may be set; FMS_SANITIZE=1 builds with
# ASan+UBSan into build-asan.
set -euo pipefail
cd "$(dirname "$0")/.."

bash scripts/install-deps.sh

jobs=${JOBS:-2}
if [ "${FMS_SANITIZE:-0}" = 1 ]; then
  build=${BUILD_DIR:-build-asan}
  extra=(-DFMS_SANITIZE=ON -DCMAKE_BUILD_TYPE=RelWithDebInfo)
else
  build=${BUILD_DIR:-build}
  extra=(-DCMAKE_BUILD_TYPE=RelWithDebInfo)
fi

cmake -S . -B "$build" "${extra[@]}" >/dev/null
cmake --build "$build" -j "$jobs"
ctest --test-dir "$build" -j "$jobs" --output-on-failure
