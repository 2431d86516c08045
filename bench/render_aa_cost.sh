#!/usr/bin/env bash
# Cost of anti-aliasing: `render --method mesh` with adaptive sampling at N = 16 and 64 against
# N = 1, on one scene (default builtin:2desks-2chairs, 512x512, 2 threads), RUNS runs each,
# interleaved so that every N sees the same machine load; medians of the pixel loop
# (render_s) and of the whole command (meshing + backprojections + render), their ratios to
# N = 1, samples taken per pixel and the share of pixels refined to N.
# usage: bench/render_aa_cost.sh [BIN] [SCENE] [SIZE] [RUNS]
set -euo pipefail
BIN=${1:-build/penumbra}
SCENE=${2:-builtin:2desks-2chairs}
SIZE=${3:-512}
RUNS=${4:-3}
OUT=$(mktemp -d)
trap 'rm -rf "$OUT"' EXIT
for r in $(seq "$RUNS"); do
  for n in 1 16 64; do
    "$BIN" render "$SCENE" --method mesh --spp "$n" --width "$SIZE" --height "$SIZE" --threads 2 \
      --stats "$OUT/n$n-r$r.json" -o "$OUT/n$n.exr" >/dev/null
  done
done
python3 - "$OUT" "$RUNS" "$SCENE" "$SIZE" <<'PY'
import json, statistics, sys
out, runs = sys.argv[1], int(sys.argv[2])
rows = {}
for n in (1, 16, 64):
    js = [json.load(open(f"{out}/n{n}-r{r}.json")) for r in range(1, runs + 1)]
    rows[n] = (statistics.median(j["render_s"] for j in js), statistics.median(j["time_s"] for j in js),
               js[0]["samples_taken"], js[0]["pixels_refined"] / (js[0]["width"] * js[0]["height"]))
print(f"scene {sys.argv[3]}, {sys.argv[4]}x{sys.argv[4]}, mesh, adaptive, box filter, 2 threads, median of {runs}")
print("| N | render s | render / N=1 | command s | command / N=1 | samples taken per pixel | pixels refined |")
print("|---:|---:|---:|---:|---:|---:|---:|")
for n, (r, t, s, f) in rows.items():
    print(f"| {n} | {r:.3f} | {r / rows[1][0]:.2f} | {t:.3f} | {t / rows[1][1]:.2f} | {s:.2f} | {100 * f:.1f} % |")
PY
