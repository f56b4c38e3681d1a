#!/bin/sh
# The search's progress line redraws itself with '\r' on a terminal only: with standard error
# a file (a log), it carries no '\r'.
# usage: progress_test.sh FMS
fms=$1
tmp=${TMPDIR:-/tmp}/fms_progress_$$
mkdir -p "$tmp"
trap 'rm -rf "$tmp"' EXIT
fail() { echo "FAIL: $*"; exit 1; }
"$fms" peg search --grid 5 --samples 6 --horizon 6 --max-evals 4 --out "$tmp/s.json" \
  >/dev/null 2>"$tmp/err" || fail "search: exit $?"
cr=$(printf '\r')
grep -q "$cr" "$tmp/err" && fail "progress with '\\r' in a log: $(od -c "$tmp/err" | head -3)"
echo "ok"
