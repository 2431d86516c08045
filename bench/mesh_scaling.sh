#!/usr/bin/env bash
# Benchmark: meshing time of builtin:office-N against n (polygons), with the exponent of
# a least-squares fit time ~ n^k, for the whole meshing and for its phases.
# Usage: bench/mesh_scaling.sh [N ...]   (default: 1 3 10 30 100)
set -euo pipefail
cd "$(dirname "$0")/.."
BIN=${PENUMBRA_BIN:-build/penumbra}
NS=("$@"); [ ${#NS[@]} -gt 0 ] || NS=(1 3 10 30 100)
OUT=$(mktemp -d)
trap 'rm -rf "$OUT"' EXIT
for N in "${NS[@]}"; do
  "$BIN" mesh "builtin:office-$N" --backprojection none --threads 1 --stats "$OUT/o$N.json" >/dev/null
done
python3 - "$OUT" "${NS[@]}" <<'PY'
import json, math, sys
out, ns = sys.argv[1], sys.argv[2:]
rows = [json.load(open(f"{out}/o{N}.json")) for N in ns]
def fit(xs, ys):
    lx, ly = [math.log(x) for x in xs], [math.log(max(y, 1e-9)) for y in ys]
    mx, my = sum(lx) / len(lx), sum(ly) / len(ly)
    return sum((a - mx) * (b - my) for a, b in zip(lx, ly)) / sum((a - mx) ** 2 for a in lx)
print("| N | n | emitters | wedges | s | total s | cast s | insert s | total s per emitter |")
print("|---|---|---|---|---|---|---|---|---|")
for N, r in zip(ns, rows):
    t = r["time_breakdown_s"]
    w = r["wedges"]["emitter_vertex_edge"] + r["wedges"]["emitter_edge_vertex"]
    print(f"| {N} | {r['n']} | {r['emitters']} | {w} | {r['s']} | {r['time_s']:.3f} | {t['cast']:.3f} | {t['insert']:.3f} | {r['time_s'] / r['emitters']:.3f} |")
n = [r["n"] for r in rows]
print()
for key, get in [("total", lambda r: r["time_s"]), ("cast", lambda r: r["time_breakdown_s"]["cast"]),
                 ("insert", lambda r: r["time_breakdown_s"]["insert"]),
                 ("total per emitter", lambda r: r["time_s"] / r["emitters"]),
                 ("cast+insert per emitter", lambda r: (r["time_breakdown_s"]["cast"] + r["time_breakdown_s"]["insert"]) / r["emitters"])]:
    print(f"fitted exponent k (time ~ n^k), {key}: {fit(n, [get(r) for r in rows]):.2f}")
PY
