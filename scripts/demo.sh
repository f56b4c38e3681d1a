#!/usr/bin/env bash
# The README's first command: install what is missing, build, and run the main job on its
# built-in default.
set -euo pipefail
cd "$(dirname "$0")/.."

bash scripts/install-deps.sh
build=${BUILD_DIR:-build}
cmake -S . -B "$build" -DCMAKE_BUILD_TYPE=RelWithDebInfo >/dev/null
cmake --build "$build" -j "${JOBS:-2}"

echo
echo "== vclc: compiling missions/demo.vcl =="
"$build/compiler/vclc" missions/demo.vcl -o "$build/demo.vclb"
echo
echo "== fms fly: the demo mission in the simulator, with the NMPC tracker =="
"$build/runtime/fms/fms" fly "$build/demo.vclb" --svg "$build/demo.svg"
echo
echo "open $build/demo.svg for the top view and altitude profile of the flight"
