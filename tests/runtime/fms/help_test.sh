#!/bin/sh
# Every fms subcommand, and every sub-subcommand (fms peg search, fms bench nmpc, ...), answers
# --help on stdout with exit status 0 and its own usage line (the lists come from the help
# itself, so a new one is covered without editing this file); the mission formats fms flies
# are named in fms --help and fms fly --help.
# usage: help_test.sh FMS
fms=$1
fail() { echo "FAIL: $*"; exit 1; }
listed() { sed -n '/^commands:/,/^$/s/^  \([a-z][a-z0-9]*\) .*/\1/p'; }
commands=$("$fms" --help | listed)
[ -n "$commands" ] || fail "fms --help lists no commands"
n=0
for c in $commands; do
  out=$("$fms" "$c" --help 2>/dev/null) || fail "fms $c --help: exit $?"
  echo "$out" | head -1 | grep -q "^usage: fms $c" || fail "fms $c --help does not start with its usage line: $out"
  n=$((n + 1))
  for s in $(echo "$out" | listed); do
    sub=$("$fms" "$c" "$s" --help 2>/dev/null) || fail "fms $c $s --help: exit $?"
    echo "$sub" | head -1 | grep -q "^usage: fms $c $s" ||
      fail "fms $c $s --help does not start with its own usage line: $(echo "$sub" | head -1)"
    n=$((n + 1))
  done
done
for f in .plan .waypoints; do
  "$fms" --help | grep -q -- "$f" || fail "fms --help does not mention $f input"
  "$fms" fly --help | grep -q -- "$f" || fail "fms fly --help does not mention $f input"
done
echo "ok: $n commands answer --help"
