#!/usr/bin/env bash
# Flying in wind, re-measured (issue 15): runs `fms fly --json` over a table of winds and
# seeds and over every mission, and prints one line per run (and, with --json, one JSON
# array). Slow (tens of minutes on a loaded machine): not part of .ci/run, whose lean
# closed-loop wind tests live in tests/e2e.
#
#   bash scripts/wind-sweep.sh [--fms PATH] [--json] [--table] [--missions] [--calm] [-- FLY-OPTIONS]
#
# --table     missions/demo.vcl in 5,0,0 8,0,0 10,0,0 12,0,0 (seed 1) and 12,3,3 14,3,3 (seeds 1-4)
# --missions  every mission in missions/ in 10,0,2 and in 14,3,3 (seed 1)
# --calm      every mission in calm air (tracking errors, for before/after comparisons)
# (none of the three: all of them). Options after -- go to every `fms fly` (e.g. --estimator off).
# Columns: mission, wind, seed, completed, failsafe, landed, landing error (m: the final
# position to the Land's goal, horizontally), final altitude (m, negative: below the ground), largest mode tracking error
# (m), largest cross-track error (m), fallbacks.
set -euo pipefail
cd "$(dirname "$0")/.."
fms=build/runtime/fms/fms
json=0
table=0
missions=0
calm=0
extra=()
while [ $# -gt 0 ]; do
  case "$1" in
    --fms) fms=${2:?--fms takes a path}; shift ;;
    --json) json=1 ;;
    --table) table=1 ;;
    --missions) missions=1 ;;
    --calm) calm=1 ;;
    --) shift; extra=("$@"); break ;;
    -h | --help) sed -n '2,/^set -euo/p' "$0" | sed '$d; s/^# \{0,1\}//'; exit 0 ;;
    *) echo "wind-sweep.sh: unknown argument '$1' (see --help)" >&2; exit 2 ;;
  esac
  shift
done
[ -x "$fms" ] || { echo "wind-sweep.sh: no fms binary at $fms (build it, or --fms PATH)" >&2; exit 2; }
if [ $table = 0 ] && [ $missions = 0 ] && [ $calm = 0 ]; then table=1 missions=1 calm=1; fi

runs=()  # "mission|wind|seed"
if [ $calm = 1 ]; then
  for m in missions/*.vcl; do runs+=("$m|0,0,0|1"); done
fi
if [ $table = 1 ]; then
  for w in 5,0,0 8,0,0 10,0,0 12,0,0; do runs+=("missions/demo.vcl|$w|1"); done
  for w in 12,3,3 14,3,3; do
    for s in 1 2 3 4; do runs+=("missions/demo.vcl|$w|$s"); done
  done
fi
if [ $missions = 1 ]; then
  for w in 10,0,2 14,3,3; do
    for m in missions/*.vcl; do runs+=("$m|$w|1"); done
  done
fi

out=$(mktemp)
trap 'rm -f "$out"' EXIT
results=()
[ $json = 1 ] || printf '%-22s %-8s %4s %-5s %-6s %7s %7s %7s %7s %5s  %s\n' mission wind seed done landed land_m alt_m mode_m xtrack_m fallb failsafe
for r in "${runs[@]}"; do
  IFS='|' read -r m w s <<<"$r"
  set +e
  "$fms" fly "$m" --wind "$w" --seed "$s" --json "${extra[@]}" >"$out" 2>/dev/null
  set -e
  line=$(python3 - "$out" "$m" "$w" "$s" <<'PY'
import json, sys
path, mission, wind, seed = sys.argv[1:]
try:
    d = json.load(open(path))
    v = d["vehicles"][0]
except Exception as e:  # no JSON: the run failed before flying
    print(json.dumps({"mission": mission, "wind": wind, "seed": int(seed), "error": str(e)}))
    sys.exit(0)
land = [w for w in v["path"]["waypoints"] if w["command"] == "Land"]
f = v["final"]
land_err = None
if land:
    g = land[-1]
    land_err = ((f["x"] - g["x"]) ** 2 + (f["y"] - g["y"]) ** 2) ** 0.5
print(json.dumps({
    "mission": mission, "wind": wind, "seed": int(seed),
    "completed": v["completed"], "failsafe": v["failsafe"], "landed": f["landed"],
    "landing_error_m": land_err, "final_altitude_m": -f["z"],
    "max_mode_err_m": max([m_["max_err_m"] for m_ in v["modes"]] or [0]),
    "max_cross_track_m": v["path"]["max_cross_track_m"],
    "fallbacks": v["tracker"]["fallbacks"], "flight_time_s": d["flight_time_s"]}))
PY
)
  results+=("$line")
  if [ $json = 0 ]; then
    python3 - "$line" <<'PY'
import json, sys
r = json.loads(sys.argv[1])
if "error" in r:
    print(f"{r['mission'][9:]:<22} {r['wind']:<8} {r['seed']:>4} ERROR {r['error']}")
    sys.exit(0)
fmt = lambda v: "-" if v is None else f"{v:.3f}"
print(f"{r['mission'][9:]:<22} {r['wind']:<8} {r['seed']:>4} {str(r['completed']):<5} "
      f"{str(r['landed']):<6} {fmt(r['landing_error_m']):>7} {r['final_altitude_m']:7.2f} "
      f"{r['max_mode_err_m']:7.3f} {r['max_cross_track_m']:7.3f} {r['fallbacks']:5d}  "
      f"{r['failsafe'] or ''}")
PY
  fi
done
if [ $json = 1 ]; then
  (IFS=,; echo "[${results[*]}]")
fi
