#!/bin/sh
# `fms policy check` without --kind tells the kind from the table the script returns.
# usage: policy_kind_test.sh FMS SOURCE_DIR
fms=$1
src=$2
tmp=${TMPDIR:-/tmp}/fms_policy_kind_$$
mkdir -p "$tmp"
trap 'rm -rf "$tmp"' EXIT
fail() { echo "FAIL: $*"; exit 1; }

out=$("$fms" policy check "$src/lua/greedy.lua") || fail "greedy: exit $?"
echo "$out" | grep -q "ok: policy 'greedy'" || fail "greedy: $out"
out=$("$fms" policy check "$src/lua/reward_protect_area.lua") || fail "reward: exit $?"
echo "$out" | grep -q "ok: reward 'protect-area'" || fail "reward: $out"
out=$("$fms" policy check "$src/lua/prior_last_seen.lua" --json) || fail "prior: exit $?"
echo "$out" | grep -q '"kind":"prior"' || fail "prior --json kind: $out"
echo "$out" | grep -q '"kind_detected":true' || fail "prior --json kind_detected: $out"
out=$("$fms" policy check "$src/lua/prior_last_seen.lua" --kind prior --json) || fail "prior --kind"
echo "$out" | grep -q '"kind_detected":false' || fail "--kind given: $out"
# --kind still overrides: a reward checked as a policy is refused for its missing act.
err=$("$fms" policy check "$src/lua/reward_protect_area.lua" --kind policy 2>&1)
[ $? -eq 1 ] || fail "reward as policy accepted"
echo "$err" | grep -q "needs a function 'act'" || fail "reward as policy: $err"

printf 'return {name = "x"}\n' > "$tmp/none.lua"
err=$("$fms" policy check "$tmp/none.lua" 2>&1)
[ $? -eq 1 ] || fail "no entry: exit"
[ "$err" = "$tmp/none.lua: cannot tell the script's kind: the returned table has no function 'act' (policy), 'weight' (reward) or 'regions' (prior)" ] ||
  fail "no entry: $err"
printf 'return {name = "x", act = function() return 0 end,\n  weight = function() return 1 end}\n' > "$tmp/both.lua"
err=$("$fms" policy check "$tmp/both.lua" 2>&1)
[ $? -eq 1 ] || fail "two entries: exit"
echo "$err" | grep -q "has 'act', 'weight'; give --kind" || fail "two entries: $err"
out=$("$fms" policy check "$tmp/both.lua" --kind reward) || fail "two entries with --kind"
printf 'return {name =\n' > "$tmp/syntax.lua"
err=$("$fms" policy check "$tmp/syntax.lua" 2>&1)
[ $? -eq 1 ] || fail "syntax: exit"
echo "$err" | grep -q "^$tmp/syntax.lua:2: " || fail "syntax: $err"
printf 'error("boom")\n' > "$tmp/chunk.lua"
err=$("$fms" policy check "$tmp/chunk.lua" --json)
[ $? -eq 1 ] || fail "chunk error: exit"
echo "$err" | grep -q '"valid":false' || fail "chunk error --json: $err"
echo "$err" | grep -q 'boom' || fail "chunk error message: $err"
# A bad entry of the one kind present is reported as that kind's error.
printf 'return {name = "x", regions = function() return {{p = 2, cell = {1, 1}}} end}\n' > "$tmp/badprior.lua"
err=$("$fms" policy check "$tmp/badprior.lua" 2>&1)
[ $? -eq 1 ] || fail "bad prior accepted"
echo "$err" | grep -q "regions" || fail "bad prior: $err"
echo "ok"
