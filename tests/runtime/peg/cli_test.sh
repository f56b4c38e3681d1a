#!/bin/sh
# fms peg end to end: help, JSON keys, exit codes for bad input.
fms="$1"; src="$2"
fail() { echo "FAIL: $*"; exit 1; }
dir="${TMPDIR:-/tmp}/fms_peg_cli_$$"; mkdir -p "$dir"; trap 'rm -rf "$dir"' EXIT
"$fms" peg --help | grep -q "fms peg eval" || fail "help"
out=$("$fms" peg eval --grid 6 --policy "$src/lua/greedy.lua" --runs 8 --json) || fail "eval exit $?"
for k in mean std ci95 max runs capped first_sight; do echo "$out" | grep -q "\"$k\"" || fail "eval key $k: $out"; done
"$fms" peg eval --grid 6 --policy "$src/lua/global_max.lua" --runs 4 > /dev/null || fail "global_max"
"$fms" peg eval --grid 6 --policy "$src/lua/boltzmann.lua" --set beta=5 --runs 4 --reward "$src/lua/reward_protect_area.lua" > /dev/null || fail "reward"
"$fms" peg eval --grid 10 --policy "$src/lua/greedy.lua" --runs 4 --prior "$src/lua/prior_last_seen.lua" > /dev/null || fail "prior"
"$fms" peg eval --grid 6 --policy "$src/lua/greedy.lua" --p-miss 1.5 2>/dev/null; [ $? -eq 1 ] || fail "bad --p-miss must exit 1"
"$fms" peg eval --grid 6 2>/dev/null; [ $? -eq 2 ] || fail "missing --policy must exit 2"
"$fms" peg eval --grid x --policy p 2>/dev/null; [ $? -eq 2 ] || fail "bad number must exit 2"
"$fms" peg eval --grid 6 --policy "$src/lua/greedy.lua" --set nosuch=1 2>"$dir/err"; [ $? -eq 1 ] || fail "unknown param must exit 1"
grep -q "nosuch" "$dir/err" || fail "unknown param message: $(cat "$dir/err")"
printf '{"params": {"beta": "x"}}' > "$dir/bad.json"
"$fms" peg eval --grid 6 --policy "$src/lua/boltzmann.lua" --params "$dir/bad.json" 2>/dev/null; [ $? -eq 1 ] || fail "bad param type must exit 1"
printf '{"params": ' > "$dir/trunc.json"
"$fms" peg eval --grid 6 --policy "$src/lua/boltzmann.lua" --params "$dir/trunc.json" 2>/dev/null; [ $? -eq 1 ] || fail "truncated param file must exit 1"
"$fms" peg eval --grid 6 --policy /nonexistent.lua 2>/dev/null; [ $? -eq 2 ] || fail "missing file must exit 2"
out=$("$fms" peg search --grid 5 --samples 6 --horizon 6 --max-evals 4 --out "$dir/s.json" --json 2>/dev/null) || fail "search exit $?"
for k in theta value evals heldout ranks threads seconds; do echo "$out" | grep -q "\"$k\"" || fail "search key $k: $out"; done
grep -q '"command": "fms peg search' "$dir/s.json" || fail "command not recorded"
# --runs is the held-out check's games (it was accepted and ignored: always 100).
"$fms" peg search --grid 5 --samples 6 --horizon 6 --max-evals 4 --runs 7 --out "$dir/r.json" 2>"$dir/err" >"$dir/out" || fail "search --runs exit $?"
grep -q "held out (7 runs)" "$dir/out" "$dir/err" || fail "search --runs 7 not honoured: $(cat "$dir/out" "$dir/err")"
"$fms" peg eval --grid 5 --policy "$src/lua/boltzmann.lua" --params "$dir/s.json" --runs 4 > /dev/null || fail "eval of a found file"
"$fms" peg search --grid 5 --samples 6 --horizon 6 --max-evals 4 --start "$dir/s.json" --out "$dir/w.json" 2>/dev/null || fail "warm start from a found file"
printf '{"params": {"alpha3": 2}}' > "$dir/a3.json"
"$fms" peg search --grid 5 --samples 6 --horizon 6 --max-evals 4 --start "$dir/a3.json" --out "$dir/w.json" 2>"$dir/err"; [ $? -eq 1 ] || fail "start with alpha3 2 must exit 1"
grep -q "alpha3" "$dir/err" || fail "start message: $(cat "$dir/err")"
printf '{"params": {"nosuch": 1}}' > "$dir/ns.json"
"$fms" peg search --grid 5 --samples 6 --horizon 6 --max-evals 4 --start "$dir/ns.json" --out "$dir/w.json" 2>/dev/null; [ $? -eq 1 ] || fail "start naming nosuch must exit 1"
"$fms" peg search --grid 5 --samples 6 --horizon 6 --max-evals 4 --start /nonexistent.json --out "$dir/w.json" 2>/dev/null; [ $? -eq 2 ] || fail "missing start file must exit 2"
# The shipped parameter files: each records the command that reproduces it (writing itself), and
# its params played on its training scenarios (seed 1, runs 0..samples-1, to H + 1) give its value.
for n in 10 20; do
  f="$src/lua/boltzmann_${n}x${n}.json"
  grep -q "\"command\": \"fms peg search --grid $n .*--out lua/boltzmann_${n}x${n}.json" "$f" || fail "$f: command"
  field() { sed -n "s/^  \"$1\": \([0-9.e+-]*\),*$/\1/p" "$f"; }
  value=$(field value); samples=$(field samples); horizon=$(field horizon); seed=$(field seed)
  [ -n "$value" ] && [ -n "$samples" ] && [ -n "$horizon" ] && [ -n "$seed" ] || fail "$f: fields"
  out=$("$fms" peg eval --grid $n --policy "$src/lua/boltzmann.lua" --params "$f" --seed "$seed" \
        --runs "$samples" --max-steps $((horizon + 1)) --threads 2 --json) || fail "$f: eval"
  echo "$out" | grep -q "\"mean\":$value," || fail "$f: value $value not reproduced: $out"
done
# A parameter file searched on another game still plays, with a warning naming what differs;
# played on its own game (or from a file that records none), it says nothing.
f="$src/lua/boltzmann_10x10.json"
"$fms" peg eval --grid 10 --policy "$src/lua/boltzmann.lua" --params "$f" --runs 2 >/dev/null 2>"$dir/err" || fail "eval on its game"
[ ! -s "$dir/err" ] || fail "no warning on the file's own game: $(cat "$dir/err")"
"$fms" peg eval --grid 12 --policy "$src/lua/boltzmann.lua" --params "$f" --runs 2 --p-false 0.05 --cell 2 >/dev/null 2>"$dir/err" || fail "eval on another game"
grep -q "warning: .*boltzmann_10x10.json was searched on another game: --grid 10 (here 12), capture 1.5 cells (here 0.75 cells), --p-false 0.1 (here 0.05)" "$dir/err" || fail "another-game warning: $(cat "$dir/err")"
printf '{"params": {"beta": 5}, "game": "not an object"}' > "$dir/g.json"
"$fms" peg eval --grid 12 --policy "$src/lua/boltzmann.lua" --params "$dir/g.json" --runs 1 >/dev/null 2>"$dir/err" || fail "a file with a malformed game record still plays"
[ ! -s "$dir/err" ] || fail "no warning without a game record: $(cat "$dir/err")"
# The planner (lua/planner.lua) with a tiny budget: its table1 row, and an eval that replays.
out=$("$fms" peg table1 --runs 4 --planner-sims 24 --json) || fail "table1 exit $?"
for k in planner decision_ms; do echo "$out" | grep -q "\"$k\"" || fail "table1 key $k: $out"; done
a=$("$fms" peg eval --grid 8 --policy "$src/lua/planner.lua" --set sims=24 --runs 3 --seed 9 --json) || fail "planner eval exit $?"
b=$("$fms" peg eval --grid 8 --policy "$src/lua/planner.lua" --set sims=24 --runs 3 --seed 9 --threads 2 --json) || fail "planner eval (2 threads) exit $?"
[ "$a" = "$b" ] || fail "the planner does not replay: $a / $b"
"$fms" peg eval --grid 8 --policy "$src/lua/planner.lua" --set sims=-1 --runs 1 2>"$dir/err"; [ $? -eq 1 ] || fail "planner sims -1 must exit 1"
grep -q "simulations must be in" "$dir/err" || fail "planner budget message: $(cat "$dir/err")"
echo ok
