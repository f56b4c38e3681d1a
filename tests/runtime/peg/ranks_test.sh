#!/bin/sh
# fms peg search on 1 rank (no mpirun), 1 rank under mpirun and 2 ranks: the value and theta
# must be identical to the last bit. Small search: CI stays lean.
fms="$1"; mpirun="$2"
dir="${TMPDIR:-/tmp}/fms_peg_ranks_$$"; mkdir -p "$dir"; trap 'rm -rf "$dir"' EXIT
args="search --grid 6 --samples 24 --horizon 12 --max-evals 10 --seed 3 --json"
fail() { echo "FAIL: $*"; tail -20 "$dir/err"; exit 1; }
# Under mpirun, in the sanitizer build: Open MPI leaves its plugins' allocations behind at
# MPI_Finalize (about 120 kB in 3,300 blocks, from components already unloaded, so no
# suppression can name them). Leak detection stays on for the run without mpirun, and ASan's
# other checks stay on everywhere; other builds ignore the variable.
mpi_asan="detect_leaks=0${ASAN_OPTIONS:+:$ASAN_OPTIONS}"
strip() { sed -e 's/"seconds":[^,}]*//' -e 's/"ranks":[0-9]*//' -e 's/"threads":[0-9]*//'; }
"$fms" peg $args --out "$dir/a.json" > "$dir/alone" 2>"$dir/err" || fail "alone: exit $?"
ASAN_OPTIONS=$mpi_asan "$mpirun" -np 1 --oversubscribe "$fms" peg $args --out "$dir/b.json" > "$dir/one" 2>>"$dir/err" || fail "1 rank: exit $?"
ASAN_OPTIONS=$mpi_asan "$mpirun" -np 2 --oversubscribe "$fms" peg $args --threads 2 --out "$dir/c.json" > "$dir/two" 2>>"$dir/err" || fail "2 ranks: exit $?"
grep -q '"ranks":2' "$dir/two" || fail "2 ranks not seen: $(cat "$dir/two")"
[ "$(strip < "$dir/alone")" = "$(strip < "$dir/one")" ] || fail "alone != 1 rank: $(cat "$dir/alone") vs $(cat "$dir/one")"
[ "$(strip < "$dir/alone")" = "$(strip < "$dir/two")" ] || fail "1 rank != 2 ranks: $(cat "$dir/alone") vs $(cat "$dir/two")"
[ -s "$dir/c.json" ] || fail "no --out file"
echo ok
