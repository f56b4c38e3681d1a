#!/usr/bin/env bash
# fms fly speed: wall time per simulated second on the demo mission, NMPC in the loop, and the
# sequencer's median cost per tick inside that loop. Target (issue 4): >= 10x faster than real
# time, i.e. <= 0.1 s of wall time per simulated second.
#
# usage: bench/vm/fly_speed.sh [BUILD_DIR] [RUNS] [MISSION]
set -euo pipefail
cd "$(dirname "$0")/../.."
build=${1:-build}
runs=${2:-3}
mission=${3:-missions/demo.vcl}
fms="$build/runtime/fms/fms"
[ -x "$fms" ] || { echo "no $fms: build the fms target first" >&2; exit 2; }
echo "mission: $mission, $runs runs, $(nproc) cores, load: $(cut -d' ' -f1-3 /proc/loadavg)"
printf '%-4s %10s %10s %14s %12s %14s\n' run flight_s wall_s wall_per_sim_s x_realtime vm_us_median
for i in $(seq 1 "$runs"); do
  "$fms" fly "$mission" --json --seed "$i" 2>/dev/null |
    jq -r --arg i "$i" '[$i, .flight_time_s, .wall_time_s, (.wall_time_s / .flight_time_s),
                          .realtime_factor, .vm_us_per_tick_median] |
                        "\(.[0]) \(.[1]*10|round/10) \(.[2]*100|round/100) \(.[3]*1000|round/1000) \(.[4]*10|round/10) \(.[5]*100|round/100)"' |
    xargs printf '%-4s %10s %10s %14s %12s %14s\n'
done
