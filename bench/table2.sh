#!/usr/bin/env bash
# Benchmark: the paper's Table 2 (e, EV k, EV Surf., EV Time, Queue EEE, EEE k, EEE Surf., EEE
# Time) for the desk scenes with the normal light and the larger one ("Src 2", builtin:S-src2),
# the complete mesh (--events all) with its incremental backprojections, one thread; counts from
# the first run, times the median of RUNS runs. Columns as in docs/BENCHMARKS.md, "EEE surfaces".
# Usage: bench/table2.sh [RUNS]   (default 3; PENUMBRA_BIN overrides build/penumbra)
set -euo pipefail
cd "$(dirname "$0")/.."
RUNS=${1:-3}
BIN=${PENUMBRA_BIN:-build/penumbra}
OUT=$(mktemp -d)
trap 'rm -rf "$OUT"' EXIT
echo "penumbra mesh --events all --backprojection incremental --threads 1, median of $RUNS runs, $(date -u +%F)"
echo
echo "| scene | e | EV k | EV Surf. | EV Time (s) | Queue EEE | EEE k | EEE Surf. | E_eEE Surf. (tagged) | EEE Time: identify + cast (s) | visible EEE / E_eEE pieces | meshing (s) | backprojections (s) |"
echo "|---|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|"
for scene in desk desk-chair 2desks 2desks-2chairs desk-src2 desk-chair-src2 2desks-src2 2desks-2chairs-src2; do
  for r in $(seq "$RUNS"); do
    "$BIN" mesh "builtin:$scene" --events all --backprojection incremental --threads 1 --stats "$OUT/$r.json" >/dev/null
  done
  python3 - "$OUT" "$RUNS" "$scene" <<'PY'
import json, statistics, sys
out, runs, scene = sys.argv[1], int(sys.argv[2]), sys.argv[3]
paper = {  # Drettakis & Fiume 1994, Table 2: e, EV k, EV Surf., EV Time, Queue EEE, EEE k, EEE Surf., EEE Time
  "desk": ("1 Desk", 372, 22.45, 73, 18.58, 46.74, 6.36, 0, 25.09),
  "desk-chair": ("1 Desk/1 Chair", 636, 27.33, 148, 36.86, 57.83, 5.9, 0, 52.1),
  "2desks": ("2 Desks", 696, 25.56, 168, 38.81, 54.27, 6.88, 0, 47.7),
  "2desks-2chairs": ("2 Desks/2 Chairs", 1152, 31.75, 394, 83.93, 67.37, 6.18, 3, 107.23),
  "desk-src2": ("1 Desk (Src 2)", 372, 18.85, 457, 18.95, 47.94, 6.22, 135, 28.9),
  "desk-chair-src2": ("1 Desk/1 Chair (Src 2)", 636, 28.41, 2002, 47.16, 62.33, 7.78, 720, 61.99),
  "2desks-src2": ("2 Desks (Src 2)", 696, 26.1, 1024, 45.83, 67.69, 7.32, 324, 62.52),
  "2desks-2chairs-src2": ("2 Desks/2 Chairs (Src 2)", 1152, 33.24, 2770, 91.45, 73.16, 6.94, 1103, 110.96)}
s = [json.load(open(f"{out}/{r}.json")) for r in range(1, runs + 1)]
med = lambda f: statistics.median(f(x) for x in s)
p = paper[scene]
print(f"| paper: {p[0]} | {p[1]} | {p[2]} | {p[3]} | {p[4]} | {p[5]} | {p[6]} | {p[7]} | — | {p[8]} | — | — | — |")
a, ne, ee = s[0], s[0]["nonemitter_ev"], s[0]["eee"]
ev_t = med(lambda x: x["nonemitter_ev"]["time_s"] + x["nonemitter_ev"]["cast_time_s"])
ident = med(lambda x: x["eee"]["nonemitter"]["time_s"] + x["eee"]["eeee"]["time_s"])
cast = med(lambda x: x["eee"]["cast"]["time_s"])
print(f"| ours: `{scene}` | {a['e']} | {ne['ev_k']:.2f} | {ne['surfaces']} | {ev_t:.3f} | "
      f"{ee['nonemitter']['queue_eee']:.2f} | {ee['nonemitter']['eee_k']:.2f} | {ee['nonemitter']['surfaces']} | "
      f"{ee['eeee']['surfaces']} ({ee['eeee']['tagged_triples']}) | {ident:.3f} + {cast:.3f} | "
      f"{ee['nonemitter']['segments']} / {ee['eeee']['segments']} | {med(lambda x: x['time_s']):.3f} | "
      f"{med(lambda x: x['bp_time_s']):.3f} |")
PY
done
