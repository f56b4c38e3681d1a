#!/bin/sh
# Golden transcripts of scripted console sessions: each SESSION.fms is run in-process and over
# the authenticated link to `fms serve`, and both outputs must equal SESSION.golden (text) and
# SESSION.json.golden (--json) once the numbers that depend on the moment are masked (decimals,
# percentages, headings). Run from the source directory. FMS_UPDATE_GOLDEN=1 rewrites the ones
# the in-process run changed, and then fails, so that a leaked variable cannot pass silently.
# usage: golden_test.sh FMS SOURCE_DIR
fms=$1
src=$2
here=$src/tests/runtime/console
tmp=${TMPDIR:-/tmp}/fms_console_golden_$$
mkdir -p "$tmp"
server=
trap '[ -n "$server" ] && kill $server 2>/dev/null; rm -rf "$tmp"' EXIT
cd "$src" || exit 2
fail() { echo "FAIL: $*"; exit 1; }
rewritten=
mask() { sed -E 's/-?[0-9]+\.[0-9]+(e-?[0-9]+)?/#/g; s/[0-9]+%/#%/g; s/heading [0-9]+ deg/heading # deg/g; s/"heading_deg":[0-9]+/"heading_deg":#/g; s/"(t|progress|altitude_m|max_err_m|seconds)":-?[0-9]+/"\1":#/g; s/"(position|velocity)":\[[^]]*\]/"\1":[#]/g'; }
check() {  # name, mode (text|json), output file
  want=$here/$1.$2.golden
  [ "$2" = text ] && want=$here/$1.golden
  mask < "$3" > "$3.masked"
  if [ -n "$FMS_UPDATE_GOLDEN" ] && [ "$4" = in-process ] && ! cmp -s "$want" "$3.masked"; then
    cp "$3.masked" "$want"
    rewritten="$rewritten $(basename "$want")"
    return
  fi
  diff -u "$want" "$3.masked" || fail "$1 ($2, $4) differs from $(basename "$want")"
}

# In-process.
for s in fly errors two policy peg; do
  for mode in text json; do
    flag=; [ $mode = json ] && flag=--json
    timeout 300 "$fms" repl --speed 20 --keep-going $flag --script "$here/$s.fms" > "$tmp/$s.$mode" 2>"$tmp/$s.err"
    rc=$?
    if [ $s = errors ] || [ $s = policy ] || [ $s = peg ]; then [ $rc -eq 1 ] || fail "$s: exit $rc, expected 1"
    else [ $rc -eq 0 ] || fail "$s: exit $rc: $(cat "$tmp/$s.err")"; fi
    check $s $mode "$tmp/$s.$mode" in-process
  done
done
# A failed command stops a script without --keep-going, with exit status 1.
printf 'status\nfrobnicate\nstatus\n' | "$fms" repl --speed 20 > "$tmp/stop.out"
[ $? -eq 1 ] || fail "a failed command did not give exit status 1"
[ "$(wc -l < "$tmp/stop.out")" -eq 2 ] || fail "the script went on after a failure: $(cat "$tmp/stop.out")"

# Over the link: the same sessions against `fms serve` (a fresh world for each), the same output
# (compared with the files just rewritten, if any).
"$fms" serve --new-key --key "$tmp/key" --help > /dev/null || fail "fms serve --help"
key_made=
for s in fly errors policy two peg; do
  for mode in text json; do
    flag=; [ $mode = json ] && flag=--json
    new=; [ -z "$key_made" ] && new=--new-key && key_made=1
    "$fms" serve $new --key "$tmp/key" --speed 20 > "$tmp/serve.out" 2>> "$tmp/serve.log" &
    server=$!
    for i in $(seq 1 100); do grep -q listening "$tmp/serve.out" 2>/dev/null && break; sleep 0.1; done
    addr=$(sed -n 's/^fms serve: listening on //p' "$tmp/serve.out")
    [ -n "$addr" ] || fail "fms serve did not say where it listens: $(cat "$tmp/serve.log")"
    timeout 300 "$fms" repl --connect "$addr" --key "$tmp/key" --keep-going $flag \
      --script "$here/$s.fms" > "$tmp/$s.$mode.link" 2>"$tmp/$s.link.err"
    check $s $mode "$tmp/$s.$mode.link" "over the link"
    kill $server
    wait $server 2>/dev/null
    server=
  done
done
# A scripted quit with a vehicle in the air is refused (exit status 1) saying what quitting
# would do to it, in-process and over the link; 'quit --force' quits.
airborne='vcl TakeoffTo (0, 0, -5) rel; Hover (0, 0, 0) rel 100 sec\nwait 6\n'
printf "${airborne}quit\nstatus\n" | "$fms" repl --speed 20 > "$tmp/quit.out"
[ $? -eq 1 ] || fail "a scripted quit with a vehicle in the air was not refused: $(cat "$tmp/quit.out")"
grep -q "^error: 1 vehicle is airborne (uav1); quitting stops the simulated world in this process" \
  "$tmp/quit.out" || fail "the refused quit did not say why: $(cat "$tmp/quit.out")"
[ "$(wc -l < "$tmp/quit.out")" -eq 3 ] || fail "the script went on after the refused quit"
printf "${airborne}quit --force\nstatus\n" | "$fms" repl --speed 20 > "$tmp/quit.out"
[ $? -eq 0 ] || fail "quit --force did not quit: $(cat "$tmp/quit.out")"
tail -n 1 "$tmp/quit.out" | grep -qx bye || fail "quit --force did not end the script"
"$fms" serve --key "$tmp/key" --speed 20 > "$tmp/serve.out" 2>> "$tmp/serve.log" &
server=$!
for i in $(seq 1 100); do grep -q listening "$tmp/serve.out" 2>/dev/null && break; sleep 0.1; done
addr=$(sed -n 's/^fms serve: listening on //p' "$tmp/serve.out")
printf "${airborne}quit\n" | "$fms" repl --connect "$addr" --key "$tmp/key" > "$tmp/quit.out"
[ $? -eq 1 ] || fail "a scripted quit over the link with a vehicle in the air was not refused"
grep -q "^error: 1 vehicle is airborne (uav1); quitting releases command: they fly on" \
  "$tmp/quit.out" || fail "the refused quit over the link did not say why: $(cat "$tmp/quit.out")"
kill $server
wait $server 2>/dev/null
server=

grep -q "authenticated" "$tmp/serve.log" || fail "the server logged no authenticated console"
[ -z "$rewritten" ] || fail "golden files rewritten:$rewritten; review them, then run without FMS_UPDATE_GOLDEN"
echo "ok"
