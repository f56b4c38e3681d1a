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
echo "== vclc --disasm $build/demo.vclb =="
"$build/compiler/vclc" --disasm "$build/demo.vclb"
