#!/bin/sh
# `fms policy check` exit codes and messages: 0 valid, 1 invalid (FILE:LINE: message), 2 usage/I-O.
# usage: policy_check_test.sh FMS SOURCE_DIR
fms=$1
src=$2
fail() { echo "FAIL: $*"; exit 1; }

out=$("$fms" policy check "$src/lua/greedy.lua") || fail "greedy: exit $?"
echo "$out" | grep -q "ok: policy 'greedy'" || fail "greedy: $out"
"$fms" policy check "$src/lua/boltzmann.lua" --json | grep -q '"valid":true' || fail "boltzmann --json"
"$fms" policy check "$src/lua/reward_protect_area.lua" --kind reward >/dev/null || fail "reward"
"$fms" policy check "$src/lua/prior_last_seen.lua" --kind prior >/dev/null || fail "prior"

err=$("$fms" policy check "$src/tests/runtime/script/bad_policy.lua" 2>&1)
rc=$?
[ $rc -eq 1 ] || fail "bad policy: exit $rc"
[ "$err" = "$src/tests/runtime/script/bad_policy.lua:5: attempt to index a nil value (field 'nothing')" ] ||
  fail "bad policy message: $err"
"$fms" policy check "$src/tests/runtime/script/bad_policy.lua" --json | grep -q '"line":5' ||
  fail "bad policy --json"

"$fms" policy check /nonexistent/x.lua 2>/dev/null
rc=$?
[ $rc -eq 2 ] || fail "missing file: exit $rc"
"$fms" policy check 2>/dev/null
rc=$?
[ $rc -eq 2 ] || fail "no file: exit $rc"
"$fms" policy check "$src/lua/greedy.lua" --bogus 2>/dev/null
rc=$?
[ $rc -eq 2 ] || fail "bad option: exit $rc"
echo '{"nonsense": 1}' > "${TMPDIR:-/tmp}/fms_policy_params_$$.json"
"$fms" policy check "$src/lua/greedy.lua" --params "${TMPDIR:-/tmp}/fms_policy_params_$$.json" 2>/dev/null
rc=$?
rm -f "${TMPDIR:-/tmp}/fms_policy_params_$$.json"
[ $rc -eq 1 ] || fail "unknown parameter: exit $rc"
# fms.vcl text in the probe run goes through the real compiler (not sent to any vehicle).
out=$("$fms" policy check "$src/tests/runtime/script/vcl_policy.lua") || fail "vcl policy: exit $?"
echo "$out" | grep -q "compiled and checked, not sent): FlyTo (1, 2, -10) abs" || fail "vcl policy: $out"
echo '{"good": 0}' > "${TMPDIR:-/tmp}/fms_policy_vcl_$$.json"
err=$("$fms" policy check "$src/tests/runtime/script/vcl_policy.lua" --params "${TMPDIR:-/tmp}/fms_policy_vcl_$$.json" 2>&1)
rc=$?
rm -f "${TMPDIR:-/tmp}/fms_policy_vcl_$$.json"
[ $rc -eq 1 ] || fail "bad vcl: exit $rc"
echo "$err" | grep -q "vcl_policy.lua:10: fms.vcl: 1:12: error: expected ',' after '2', found ')'" || fail "bad vcl: $err"
# The file fms peg search --out writes is a parameter file for every --params (issue 27): its
# "params" are taken, the rest describes the search ('game' must be a number, before).
out=$("$fms" policy check "$src/lua/boltzmann.lua" --params "$src/lua/boltzmann_10x10.json" 2>&1) ||
  fail "search file: exit $?: $out"
echo "$out" | grep -q "alpha5=20" || fail "search file: its params not taken: $out"
echo "ok"
