#!/usr/bin/env bash
# Benchmark: the paper's Table 1 (n, s, m, max m, l, p, Grid and NoGrid time) for the
# office scenes, D0 + emitter EV events, one thread, median of RUNS runs of each configuration
# (Grid and NoGrid alternate within each run so they share the machine's state).
# Usage: bench/mesh_table1.sh [RUNS]   (default 5)
set -euo pipefail
cd "$(dirname "$0")/.."
RUNS=${1:-5}
BIN=${PENUMBRA_BIN:-build/penumbra}
OUT=$(mktemp -d)
trap 'rm -rf "$OUT"' EXIT
echo "penumbra mesh --backprojection none --threads 1 (D0 + emitter EV), median of $RUNS runs, $(date -u +%F)"
echo
echo "| scene | | n | s | Grid s | NoGrid s | NoGrid/Grid | m | max m | l | p | cast Grid s | cast NoGrid/Grid |"
echo "|---|---|---|---|---|---|---|---|---|---|---|---|---|"
for scene in table desk desk-chair 2desks 2desks-2chairs; do
  for r in $(seq "$RUNS"); do
    "$BIN" mesh "builtin:$scene" --backprojection none --threads 1 --stats "$OUT/g$r.json" >/dev/null
    "$BIN" mesh "builtin:$scene" --backprojection none --threads 1 --no-grid --stats "$OUT/n$r.json" >/dev/null
  done
  python3 - "$OUT" "$RUNS" "$scene" <<'PY'
import json, statistics, sys
out, runs, scene = sys.argv[1], int(sys.argv[2]), sys.argv[3]
paper = {  # Drettakis & Fiume 1994, Table 1: n, s, Grid, NoGrid, m, max m, l, p (SGI Indigo 2)
  "table": (55, 360, 6.34, 9.29, 1.60, 5, 17.89, 1.19),
  "desk": (187, 1256, 44.42, 139.07, 2.09, 16, 13.48, 1.15),
  "desk-chair": (331, 2437, 98.48, 527.30, 1.91, 16, 16.20, 1.14),
  "2desks": (349, 2488, 89.25, 626.43, 2.13, 29, 14.07, 1.15),
  "2desks-2chairs": (601, 4829, 181.01, 2302.27, 1.98, 29, 17.80, 1.27)}
g = [json.load(open(f"{out}/g{r}.json")) for r in range(1, runs + 1)]
n = [json.load(open(f"{out}/n{r}.json")) for r in range(1, runs + 1)]
med = statistics.median
tg, tn = med([x["time_s"] for x in g]), med([x["time_s"] for x in n])
cg, cn = med([x["time_breakdown_s"]["cast"] for x in g]), med([x["time_breakdown_s"]["cast"] for x in n])
s = g[0]
print(f"| {scene} | penumbra | {s['n']} | {s['s']} | {tg:.3f} | {tn:.3f} | {tn/tg:.2f} | {s['m_avg']:.2f} | {s['m_max']} | {s['l_avg']:.2f} | {s['p_avg']:.2f} | {cg:.4f} | {cn/cg:.2f} |")
p = paper[scene]
print(f"| | paper | {p[0]} | {p[1]} | {p[2]} | {p[3]} | {p[3]/p[2]:.2f} | {p[4]} | {p[5]} | {p[6]} | {p[7]} | | |")
PY
done
