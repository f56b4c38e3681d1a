#!/usr/bin/env bash
# Mutation smoke test: does the suite catch small, deliberate bugs?
#
# Applies, one at a time, the curated source mutations in scripts/mutants/*.mutant, rebuilds
# incrementally, runs the tests that mutant names, and reports it killed (some test failed) or
# survived (every test passed: a gap in the suite). The tree is restored to its exact previous
# contents after each mutant and whatever happens (error, Ctrl-C). Slow: not part of .ci/run.
#
#   bash scripts/mutants.sh [--json] [--only REGEX] [--list] [--check] [--no-baseline] [-j N]
#
# --check only tells whether every mutant still applies to the sources (no build, no tests).
#
# BUILD_DIR (default build) is configured if it has no CMakeCache.txt; MUTANT_LOG_DIR, if set,
# keeps each mutant's test log. Exit status: 0 every
# mutant killed, 1 a mutant survived, no longer applies or does not build, 2 usage, setup or
# baseline failure.
#
# A mutant file (see scripts/mutants/README.md):
#   # what bug it simulates (comment lines, any number)
#   file: path/from/the/repository/root.cpp
#   build: cmake targets to rebuild (space separated)
#   test: ctest -R regular expression of the tests that must catch it
#   --- original
#   exact lines of the file, which must occur exactly once
#   +++ mutant
#   the lines that replace them (nothing: they are deleted)
set -euo pipefail
shopt -u patsub_replacement 2>/dev/null || true
cd "$(dirname "$0")/.."
root=$(pwd)

json=0
only=
list=0
baseline=1
jobs=${JOBS:-2}
while [ $# -gt 0 ]; do
  case "$1" in
    --json) json=1 ;;
    --only) only=${2:?--only takes a regular expression}; shift ;;
    --list) list=1 ;;
    --check) list=2 ;;
    --no-baseline) baseline=0 ;;
    -j) jobs=${2:?-j takes a number}; shift ;;
    -h | --help) sed -n '2,/^set -euo/p' "$0" | sed '$d; s/^# \{0,1\}//'; exit 0 ;;
    *) echo "mutants.sh: unknown argument '$1' (see --help)" >&2; exit 2 ;;
  esac
  shift
done
build=${BUILD_DIR:-build}
case "$build" in /*) ;; *) build="$root/$build" ;; esac
test_timeout=${MUTANT_TEST_TIMEOUT:-300}

# Progress goes to stdout, or to stderr with --json (stdout is then the JSON object alone).
say() { if [ "$json" = 0 ]; then printf '%s\n' "$*"; else printf '%s\n' "$*" >&2; fi; }
die() { echo "mutants.sh: $*" >&2; exit 2; }

work=$(mktemp -d "${TMPDIR:-/tmp}/fms-mutants.XXXXXX")
mutated=     # the file currently mutated, if any
backup=      # its exact original contents
restore() {
  if [ -n "$mutated" ]; then
    cp "$backup" "$root/$mutated"  # a fresh mtime, so the next build recompiles it
    mutated=
  fi
}
cleanup() {
  local status=$?
  restore
  rm -rf "$work"
  exit "$status"
}
trap cleanup EXIT
trap 'exit 130' INT
trap 'exit 143' TERM
trap 'exit 129' HUP

# Parses one mutant file into $work/{original,mutant} and the variables m_file, m_build, m_test.
parse() {
  local f=$1
  m_file=$(sed -n 's/^file: *//p' "$f" | head -n1)
  m_build=$(sed -n 's/^build: *//p' "$f" | head -n1)
  m_test=$(sed -n 's/^test: *//p' "$f" | head -n1)
  awk '/^--- original$/ { on = 1; next } /^\+\+\+ mutant$/ { exit } on' "$f" >"$work/original"
  awk 'on; /^\+\+\+ mutant$/ { on = 1 }' "$f" >"$work/mutant"
  [ -n "$m_file" ] && [ -n "$m_build" ] && [ -n "$m_test" ] && [ -s "$work/original" ] &&
    grep -q '^+++ mutant$' "$f"
}

mapfile -t files < <(ls "$root"/scripts/mutants/*.mutant 2>/dev/null | sort)
[ "${#files[@]}" -gt 0 ] || die "no mutants in scripts/mutants/"
names=()
for f in "${files[@]}"; do
  name=$(basename "$f" .mutant)
  if [ -n "$only" ] && ! [[ $name =~ $only ]]; then continue; fi
  parse "$f" || die "$f: needs file:, build:, test:, '--- original' (not empty) and '+++ mutant'"
  names+=("$name")
  if [ "$list" = 1 ]; then printf '%-40s %-34s %s\n' "$name" "$m_file" "$m_test"; fi
  if [ "$list" = 2 ]; then
    # --check: does each mutant still apply? (no build, no tests)
    if [ ! -f "$root/$m_file" ]; then
      echo "STALE    $name: $m_file no longer exists"; stale_count=$((${stale_count:-0} + 1))
    else
      IFS= read -r -d '' content <"$root/$m_file" || true
      IFS= read -r -d '' original <"$work/original" || true
      rest=${content#*"$original"}
      if [ "$rest" = "$content" ] || [[ $rest == *"$original"* ]]; then
        echo "STALE    $name: its original text is missing or not unique in $m_file"
        stale_count=$((${stale_count:-0} + 1))
      fi
    fi
  fi
done
[ "$list" = 1 ] && exit 0
if [ "$list" = 2 ]; then
  echo "${#names[@]} mutants, ${stale_count:-0} no longer apply"
  [ "${stale_count:-0}" = 0 ] && exit 0 || exit 1
fi
[ "${#names[@]}" -gt 0 ] || die "no mutant matches --only '$only'"

if [ ! -f "$build/CMakeCache.txt" ]; then
  say "configuring $build"
  cmake -S "$root" -B "$build" -DCMAKE_BUILD_TYPE=RelWithDebInfo >"$work/configure.log" 2>&1 ||
    { cat "$work/configure.log" >&2; die "cmake configure failed"; }
fi

start_all=$(date +%s)
all_targets=()
all_tests=()
for name in "${names[@]}"; do
  parse "$root/scripts/mutants/$name.mutant"
  # shellcheck disable=SC2206
  all_targets+=($m_build)
  all_tests+=("$m_test")
done
mapfile -t all_targets < <(printf '%s\n' "${all_targets[@]}" | sort -u)

# The unmutated tree must build and pass the same tests, or every mutant would look killed.
say "building ${all_targets[*]}"
cmake --build "$build" -j "$jobs" --target "${all_targets[@]}" >"$work/build.log" 2>&1 ||
  { tail -n 40 "$work/build.log" >&2; die "the unmutated tree does not build"; }
if [ "$baseline" = 1 ]; then
  # CTest's regular expressions take few parentheses: the union is a list of test numbers.
  mapfile -t numbers < <(printf '%s\n' "${all_tests[@]}" | sort -u | while IFS= read -r p; do
    ctest --test-dir "$build" -N -R "$p" | sed -n 's/^ *Test *#\([0-9]*\):.*/\1/p'
  done | sort -un)
  [ "${#numbers[@]}" -gt 0 ] || die "no test matches any mutant's test: pattern"
  say "baseline: the ${#numbers[@]} selected tests on the unmutated tree"
  if ! ctest --test-dir "$build" -I "0,0,0,$(IFS=,; echo "${numbers[*]}")" --timeout "$test_timeout" \
    -j "$jobs" >"$work/baseline.log" 2>&1; then
    sed -n '/tests FAILED/,$p' "$work/baseline.log" >&2
    die "the unmutated tree fails its tests: fix that first"
  fi
fi

killed=0
survivors=()
stale=()
broken=()
results=()
for name in "${names[@]}"; do
  f="$root/scripts/mutants/$name.mutant"
  parse "$f"
  t0=$(date +%s)
  target="$root/$m_file"
  if [ ! -f "$target" ]; then
    say "STALE    $name: $m_file no longer exists"
    stale+=("$name")
    results+=("{\"name\": \"$name\", \"status\": \"stale\", \"by\": []}")
    continue
  fi
  IFS= read -r -d '' content <"$target" || true
  IFS= read -r -d '' original <"$work/original" || true
  mutant_text=
  IFS= read -r -d '' mutant_text <"$work/mutant" || true
  rest=${content#*"$original"}
  if [ "$rest" = "$content" ] || [[ $rest == *"$original"* ]]; then
    if [ "$rest" = "$content" ]; then why="its original text is no longer in $m_file"
    else why="its original text occurs more than once in $m_file"; fi
    say "STALE    $name: $why"
    stale+=("$name")
    results+=("{\"name\": \"$name\", \"status\": \"stale\", \"by\": []}")
    continue
  fi
  backup="$work/backup"
  cp "$target" "$backup"
  mutated=$m_file
  printf '%s' "${content%%"$original"*}$mutant_text$rest" >"$target"
  # shellcheck disable=SC2086
  if ! cmake --build "$build" -j "$jobs" --target $m_build >"$work/m.log" 2>&1; then
    restore
    say "BROKEN   $name: the mutant does not compile (fix the mutant); first error:"
    grep -m1 -A3 'error' "$work/m.log" | sed 's/^/           /' >&2 || true
    broken+=("$name")
    results+=("{\"name\": \"$name\", \"status\": \"broken\", \"by\": []}")
    continue
  fi
  status=survived
  by=()
  if ! ctest --test-dir "$build" -R "$m_test" --no-tests=error --timeout "$test_timeout" \
    -j "$jobs" >"$work/m.log" 2>&1; then
    mapfile -t by < <(sed -n '/The following tests FAILED:/,$p' "$work/m.log" |
      sed -n 's/^[[:space:]]*[0-9]* - \([^ ]*\) .*(.*/\1/p')
    if grep -q 'No tests were found' "$work/m.log"; then
      status=stale
    else
      status=killed
    fi
  fi
  restore
  if [ -n "${MUTANT_LOG_DIR:-}" ]; then mkdir -p "$MUTANT_LOG_DIR" && cp "$work/m.log" "$MUTANT_LOG_DIR/$name.log"; fi
  dt=$(($(date +%s) - t0))
  by_json=$(printf '"%s", ' "${by[@]}")
  by_json="[${by_json%, }]"
  [ "${#by[@]}" = 0 ] && by_json="[]"
  case "$status" in
    killed)
      killed=$((killed + 1))
      say "killed   $name (${dt} s) by ${by[*]:-a test}" ;;
    survived)
      survivors+=("$name")
      say "SURVIVED $name (${dt} s): no test in '$m_test' failed" ;;
    stale)
      stale+=("$name")
      say "STALE    $name: no test matches '$m_test'" ;;
  esac
  results+=("{\"name\": \"$name\", \"status\": \"$status\", \"seconds\": $dt, \"by\": $by_json}")
done
total_s=$(($(date +%s) - start_all))

# Leave the build tree matching the restored sources.
cmake --build "$build" -j "$jobs" --target "${all_targets[@]}" >"$work/build.log" 2>&1 ||
  echo "mutants.sh: warning: rebuilding the restored tree failed" >&2

n=${#names[@]}
if [ "$json" = 1 ]; then
  quote() { if [ $# -gt 0 ]; then printf '"%s", ' "$@" | sed 's/, $//'; fi; }
  printf '{"mutants": %d, "killed": %d, "survivors": [%s], "stale": [%s], "broken": [%s], ' \
    "$n" "$killed" "$(quote "${survivors[@]}")" "$(quote "${stale[@]}")" "$(quote "${broken[@]}")"
  printf '"seconds": %d, "results": [%s]}\n' "$total_s" "$(IFS=,; echo "${results[*]}" | sed 's/},{/}, {/g')"
else
  echo
  echo "$n mutants: $killed killed, ${#survivors[@]} survived, ${#stale[@]} no longer apply," \
    "${#broken[@]} do not build; ${total_s} s"
  [ "${#survivors[@]}" = 0 ] || echo "survivors: ${survivors[*]}"
  [ "${#stale[@]}" = 0 ] || echo "no longer apply (update them): ${stale[*]}"
  [ "${#broken[@]}" = 0 ] || echo "do not build (fix them): ${broken[*]}"
fi
[ "$killed" = "$n" ]
