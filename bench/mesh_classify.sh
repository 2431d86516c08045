#!/usr/bin/env bash
# Meshing time with its phase breakdown and the backprojection time, one thread, median of RUNS
# runs per scene: `penumbra mesh SCENE --backprojection incremental --threads 1 --stats F`.
# Usage: bench/mesh_classify.sh [RUNS] [SCENE...]   (default 5; builtin:2desks-2chairs builtin:office-3)
set -euo pipefail
cd "$(dirname "$0")/.."
RUNS=${1:-5}
shift || true
SCENES=("$@")
[ ${#SCENES[@]} -gt 0 ] || SCENES=(builtin:2desks-2chairs builtin:office-3)
BIN=${PENUMBRA_BIN:-build/penumbra}
OUT=$(mktemp -d)
trap 'rm -rf "$OUT"' EXIT
echo "penumbra mesh SCENE --backprojection incremental --threads 1, median of $RUNS runs, $(date -u +%F)"
echo
echo "| scene | faces | mesh s | grid | wedges | cast | insert | classify | bp s | mesh + bp s | classify explicit calls | bp explicit faces | bp fallbacks |"
echo "|---|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|"
for scene in "${SCENES[@]}"; do
  for r in $(seq "$RUNS"); do
    "$BIN" mesh "$scene" --backprojection incremental --threads 1 --stats "$OUT/s$r.json" >/dev/null
  done
  python3 - "$OUT" "$RUNS" "$scene" <<'PY'
import json, statistics, sys
out, runs, scene = sys.argv[1], int(sys.argv[2]), sys.argv[3]
s = [json.load(open(f"{out}/s{r}.json")) for r in range(1, runs + 1)]
med = lambda f: statistics.median([f(x) for x in s])
b = lambda k: med(lambda x: x["time_breakdown_s"][k])
x = s[0]
print(f"| {scene} | {x['s']} | {med(lambda x: x['time_s']):.3f} | {b('grid_and_d0'):.3f} | {b('wedges'):.3f} | {b('cast'):.3f} | "
      f"{b('insert'):.3f} | {b('classify'):.3f} | {med(lambda x: x['bp_time_s']):.3f} | "
      f"{med(lambda x: x['time_s'] + x['bp_time_s']):.3f} | {x.get('classified_by_explicit', '-')} | "
      f"{x['bp']['explicit_faces']} | {x['bp_fallbacks']} |")
PY
done
