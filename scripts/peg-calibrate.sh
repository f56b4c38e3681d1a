#!/usr/bin/env bash
# The calibration of the game's sensor and evader defaults against the paper's greedy column
# (docs/peg.md, "Calibration of the defaults"): plays lua/greedy.lua with `fms peg eval` on
# 10x10 and 20x20 over a grid of settings and prints one JSON line per setting, then the choice.
# Slow (about 15 minutes on 2 cores for the full grid): not part of .ci/run.
#
#   bash scripts/peg-calibrate.sh [--fms PATH] [--runs R] [--seed S] [--focused|--both]
#                                 [--refine R2]
#
# The full grid: view {2, 3, 4} x evader-stay {0.2, 0.5, 0.8} x p-miss {0, 0.2, 0.4} x
# p-false {0, 0.01, 0.02, 0.05} x greedy beta {5, 10, 20, 50, 100}; --focused: view {4, 5} x
# evader-stay 0.2 x p-miss {0.1, 0.2, 0.3, 0.4} x p-false {0.02, 0.05, 0.1} x beta {7, 10, 15};
# --both: the two, each setting once. --refine R2: then replay at R2 runs every setting whose
# means score is within 0.08 of the least (four times the tie band: at 1000 runs a means score's
# standard error is at most about 0.015) and choose among the replayed rows by the same rule.
# The rule (fixed before any policy-search number was looked at): the means score
# ((m10 - 7.3) / 4.8)^2 + ((m20 - 42.3) / 19.2)^2 is minimised; among the settings within
# 0.02 of it (about two standard errors of a 1000-run mean), the one with the least column
# score (the means score plus the same terms for the standard deviations) is chosen.
set -euo pipefail
cd "$(dirname "$0")/.."
fms=build/runtime/fms/fms
runs=1000
seed=7
focused=0
refine=0
while [ $# -gt 0 ]; do
  case "$1" in --fms|--runs|--seed|--refine) [ $# -ge 2 ] || { echo "peg-calibrate: $1 needs a value" >&2; exit 2; } ;; esac
  case "$1" in
    --fms) fms="$2"; shift 2 ;;
    --runs) runs="$2"; shift 2 ;;
    --seed) seed="$2"; shift 2 ;;
    --refine) refine="$2"; shift 2 ;;
    --focused) focused=1; shift ;;
    --both) focused=2; shift ;;
    -h|--help) sed -n '2,19p' "$0"; exit 0 ;;
    *) echo "peg-calibrate: unknown option '$1' (--help lists them)" >&2; exit 2 ;;
  esac
done
[ -x "$fms" ] || { echo "peg-calibrate: no fms at '$fms' (build first, or give --fms PATH)" >&2; exit 2; }
case "$refine" in ''|*[!0-9]*) echo "peg-calibrate: --refine needs a run count, got '$refine'" >&2; exit 2 ;; esac
exec python3 - "$fms" "$runs" "$seed" "$focused" "$refine" <<'EOF'
import itertools, json, subprocess, sys
fms, runs, seed, focused, refine = sys.argv[1], sys.argv[2], sys.argv[3], int(sys.argv[4]), int(sys.argv[5])
paper = {10: (7.3, 4.8), 20: (42.3, 19.2)}
full = list(itertools.product([2, 3, 4], [0.2, 0.5, 0.8], [0, 0.2, 0.4], [0, 0.01, 0.02, 0.05],
                              [5, 10, 20, 50, 100]))
narrow = list(itertools.product([4, 5], [0.2], [0.1, 0.2, 0.3, 0.4], [0.02, 0.05, 0.1], [7, 10, 15]))
grid = [full, narrow, list(dict.fromkeys(full + narrow))][focused]

def play(view, stay, q, p, beta, runs):
    row = {"view": view, "evader_stay": stay, "p_miss": q, "p_false": p, "beta": beta, "runs": int(runs)}
    for n in (10, 20):
        out = subprocess.run([fms, "peg", "eval", "--grid", str(n), "--policy", "lua/greedy.lua",
                              "--set", f"beta={beta}", "--runs", str(runs), "--seed", seed, "--threads", "2",
                              "--view", str(view), "--evader-stay", str(stay), "--p-miss", str(q),
                              "--p-false", str(p), "--json"], capture_output=True, text=True, check=True)
        r = json.loads(out.stdout)
        row[f"mean{n}"], row[f"std{n}"] = round(r["mean"], 3), round(r["std"], 3)
    means = sum(((row[f"mean{n}"] - paper[n][0]) / paper[n][1]) ** 2 for n in (10, 20))
    spreads = sum(((row[f"std{n}"] - paper[n][1]) / paper[n][1]) ** 2 for n in (10, 20))
    row["score_means"], row["score_column"] = round(means, 4), round(means + spreads, 4)
    print(json.dumps(row), flush=True)
    return row

rows = [play(*setting, runs) for setting in grid]
if refine:
    least = min(r["score_means"] for r in rows)
    near = [r for r in rows if r["score_means"] <= least + 0.08]
    print(f"refining {len(near)} settings at {refine} runs", flush=True)
    rows = [play(r["view"], r["evader_stay"], r["p_miss"], r["p_false"], r["beta"], refine) for r in near]
best = min(r["score_means"] for r in rows)
tied = [r for r in rows if r["score_means"] <= best + 0.02]
print("chosen:", json.dumps(min(tied, key=lambda r: r["score_column"])))
EOF
