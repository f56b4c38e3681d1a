#!/bin/sh
# "-" is standard output for every output option, as for vclc -o -: fms fly --svg/--geojson/
# --kml/--log, fms plan --svg, fms peg search --out, fms peg fly --svg, fms bench nmpc
# --telemetry. The command's own text then goes to standard error, no file named "-" is made,
# and two outputs on standard output (or one with --json, which holds it) are a usage error.
# usage: dash_output_test.sh FMS SOURCE_DIR
fms=$1
src=$2
tmp=${TMPDIR:-/tmp}/fms_dash_$$
mkdir -p "$tmp"
trap 'rm -rf "$tmp"' EXIT
cd "$tmp" || exit 1
fail() { echo "FAIL: $*"; exit 1; }
no_dash() { [ -e "$tmp/-" ] && fail "$1 wrote a file named '-'"; rm -f "$tmp/-"; }
printf 'TakeoffTo (0, 0, -3) abs\nLand\n' >hop.vcl

"$fms" fly "$src/missions/demo.vcl" --svg - >out 2>err || fail "fly --svg -: exit $?: $(cat err)"
no_dash "fly --svg -"
head -c 4 out | grep -q "<svg" || fail "fly --svg -: no SVG on stdout: $(head -c 200 out)"
tail -n 1 out | grep -q "^</svg>$" || fail "fly --svg -: stdout is more than the SVG"
grep -q "demo.vcl: completed" err || fail "fly --svg -: the summary is not on stderr: $(cat err)"
grep -q "wrote" err && fail "fly --svg -: says it wrote a file: $(cat err)"

"$fms" fly hop.vcl --quiet --geojson - --kml hop.kml >out 2>err || fail "fly --geojson -: exit $?"
no_dash "fly --geojson -"
python3 -c "import json,sys; assert json.load(sys.stdin)['type'] == 'FeatureCollection'" <out ||
  fail "fly --geojson -: stdout is not the GeoJSON: $(head -c 200 out)"
grep -q "<kml" hop.kml || fail "fly --kml FILE beside --geojson -: no KML"
grep -q "wrote hop.kml" err || fail "fly: the file written is not named on stderr: $(cat err)"

"$fms" fly hop.vcl --kml - >out 2>/dev/null || fail "fly --kml -: exit $?"
grep -q "<kml" out || fail "fly --kml -: no KML on stdout"
"$fms" fly hop.vcl --log - >out 2>/dev/null || fail "fly --log -: exit $?"
no_dash "fly --log -"
head -n 1 out | grep -q "^t,vehicle,x,y,z" || fail "fly --log -: no CSV header: $(head -n 1 out)"
grep -q "completed\|TakeoffTo" out && fail "fly --log -: the report is mixed into the CSV"

# Two outputs on standard output, or one beside --json: usage errors (2) naming both.
"$fms" fly hop.vcl --svg - --log - >out 2>err
[ $? -eq 2 ] || fail "fly --svg - --log -: exit status"
grep -q "fms fly: error: --svg and --log both write standard output (-); one may" err ||
  fail "fly --svg - --log -: $(cat err)"
[ -s out ] && fail "fly --svg - --log -: printed on stdout: $(cat out)"
"$fms" fly hop.vcl --geojson - --json >out 2>err
[ $? -eq 2 ] || fail "fly --geojson - --json: exit status"
grep -q "fms fly: error: --geojson: - is standard output, which --json holds" err ||
  fail "fly --geojson - --json: $(cat err)"
python3 -c "import json,sys; j=json.load(sys.stdin); assert j['kind'] == 'usage'" <out ||
  fail "fly --geojson - --json: stdout is not the usage error's object: $(cat out)"
no_dash "the usage errors"

"$fms" plan "$src/missions/demo.vcl" --svg - >out 2>err || fail "plan --svg -: exit $?"
no_dash "plan --svg -"
head -c 4 out | grep -q "<svg" || fail "plan --svg -: no SVG on stdout"
grep -q "commands planned" err || fail "plan --svg -: the plan is not on stderr: $(cat err)"
"$fms" plan "$src/missions/demo.vcl" --svg - --json >/dev/null 2>err
[ $? -eq 2 ] || fail "plan --svg - --json: exit status"

"$fms" peg search --grid 5 --samples 6 --horizon 6 --max-evals 4 --out - >out 2>err ||
  fail "peg search --out -: exit $?: $(cat err)"
no_dash "peg search --out -"
python3 -c "import json,sys; j=json.load(sys.stdin); assert 'params' in j and j['policy'] == 'boltzmann.lua'" <out ||
  fail "peg search --out -: stdout is not the parameter file: $(cat out)"
grep -q "written to standard output" err || fail "peg search --out -: $(cat err)"
"$fms" peg search --grid 5 --out - --json >/dev/null 2>err
[ $? -eq 2 ] || fail "peg search --out - --json: exit status"
grep -q "\-\-out: - is standard output" err || fail "peg search --out - --json: $(cat err)"
"$fms" peg fly --svg - --json >/dev/null 2>err
[ $? -eq 2 ] || fail "peg fly --svg - --json: exit status"
grep -q "\-\-svg: - is standard output" err || fail "peg fly --svg - --json: $(cat err)"

"$fms" bench nmpc --maneuver step_10m --duration-scale 0.1 --no-baseline --telemetry - >out 2>err ||
  fail "bench nmpc --telemetry -: exit $?"
no_dash "bench nmpc --telemetry -"
head -n 1 out | grep -q "^t,vehicle,x" || fail "bench --telemetry -: no CSV: $(head -n 1 out)"
grep -q "step_10m" err || fail "bench --telemetry -: the table is not on stderr: $(cat err)"
grep -q "step_10m" out && fail "bench --telemetry -: the table is mixed into the CSV"
"$fms" bench nmpc --telemetry - --json >/dev/null 2>err
[ $? -eq 2 ] || fail "bench nmpc --telemetry - --json: exit status"
echo "ok"
