#!/bin/sh
# Every fms subcommand answers --help on stdout with exit status 0 (the list comes from
# `fms --help`, so a new subcommand is covered without editing this file).
# usage: help_test.sh FMS
fms=$1
fail() { echo "FAIL: $*"; exit 1; }
commands=$("$fms" --help | sed -n 's/^  \([a-z][a-z]*\) .*/\1/p')
[ -n "$commands" ] || fail "fms --help lists no commands"
for c in $commands; do
  out=$("$fms" "$c" --help 2>/dev/null) || fail "fms $c --help: exit $?"
  echo "$out" | grep -q "usage: fms $c" || fail "fms $c --help does not start with a usage line: $out"
done
echo "ok: $(echo $commands | wc -w) subcommands answer --help"
