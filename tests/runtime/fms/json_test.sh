#!/bin/sh
# --json means one JSON object on standard output, success or failure: fms fly with a mission
# that cannot be read or is rejected prints {"ok": false, "missions": [...]} with the reason
# and the diagnostics, and no "nothing flown" on stderr. A file that cannot be read says why.
# usage: json_test.sh FMS SOURCE_DIR [VCLC]
fms=$1
src=$2
tmp=${TMPDIR:-/tmp}/fms_json_$$
mkdir -p "$tmp"
trap 'rm -rf "$tmp"' EXIT
fail() { echo "FAIL: $*"; exit 1; }
json() { python3 -c "import json,sys; j=json.load(sys.stdin); $1" || fail "$2"; }

"$fms" fly "$tmp/nope.vcl" --json >"$tmp/out" 2>"$tmp/err"
[ $? -eq 2 ] || fail "unreadable mission: exit status"
json "assert j['ok'] is False and 'No such file or directory' in j['missions'][0]['error']" \
  "unreadable mission --json: $(cat "$tmp/out")" <"$tmp/out"
grep -q "nothing flown" "$tmp/err" && fail "--json still says 'nothing flown': $(cat "$tmp/err")"
grep -q "cannot read $tmp/nope.vcl: No such file or directory" "$tmp/err" || fail "no reason: $(cat "$tmp/err")"
"$fms" fly "$tmp" 2>"$tmp/err"
[ $? -eq 2 ] || fail "a directory: exit status"
grep -q "cannot read $tmp: Is a directory" "$tmp/err" || fail "a directory: $(cat "$tmp/err")"

printf 'TakeoffTo(abs 0, 0, 10\nLand()\n' >"$tmp/bad.vcl"
"$fms" fly "$tmp/bad.vcl" "$src/missions/demo.vcl" --json >"$tmp/out" 2>/dev/null
[ $? -eq 1 ] || fail "rejected mission: exit status"
json "m=j['missions']; assert j['ok'] is False and not m[0]['ok'] and m[0]['diagnostics'][0]['severity'] == 'error' and m[1]['ok']" \
  "rejected mission --json: $(cat "$tmp/out")" <"$tmp/out"
# A usage error under --json is a JSON object too (stdout was empty), for fms and vclc alike.
"$fms" fly "$src/missions/demo.vcl" --seed nope --json >"$tmp/out" 2>"$tmp/err"
[ $? -eq 2 ] || fail "usage error: exit status"
json "assert j['ok'] is False and j['kind'] == 'usage' and j['command'] == 'fms fly' and '--seed' in j['error']" \
  "usage error --json: $(cat "$tmp/out")" <"$tmp/out"
grep -q "fms fly: error: " "$tmp/err" || fail "usage error not on stderr: $(cat "$tmp/err")"
"$fms" fly "$src/missions/demo.vcl" --seed nope >"$tmp/out" 2>/dev/null
[ -s "$tmp/out" ] && fail "without --json a usage error printed on stdout: $(cat "$tmp/out")"
if [ -n "$3" ]; then
  "$3" "$src/missions/demo.vcl" --frob --json >"$tmp/out" 2>/dev/null
  [ $? -eq 2 ] || fail "vclc usage error: exit status"
  json "assert j['ok'] is False and j['kind'] == 'usage' and j['command'] == 'vclc'" \
    "vclc usage error --json: $(cat "$tmp/out")" <"$tmp/out"
fi
echo "ok"
