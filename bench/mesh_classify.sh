#!/usr/bin/env bash
# Meshing plus backprojections with the phase breakdown, one thread, median of RUNS runs per
# scene and binary: `penumbra mesh SCENE --backprojection incremental --threads 1 --stats F`.
# Several binaries (BINS="old new") alternate within each run, so they share the machine's state.
# Usage: [BINS="a b"] bench/mesh_classify.sh [RUNS] [SCENE...]
#        (default 5; builtin:2desks-2chairs builtin:office-3; BINS default build/penumbra)
set -euo pipefail
cd "$(dirname "$0")/.."
RUNS=${1:-5}
shift || true
SCENES=("$@")
[ ${#SCENES[@]} -gt 0 ] || SCENES=(builtin:2desks-2chairs builtin:office-3)
read -r -a BINS <<< "${BINS:-build/penumbra}"
OUT=$(mktemp -d)
trap 'rm -rf "$OUT"' EXIT
echo "penumbra mesh SCENE --backprojection incremental --threads 1, median of $RUNS runs, $(date -u +%F)"
echo
echo "| scene | binary | faces | mesh s | cast | insert | classify in meshing | bp s | classify from bp | mesh + bp s | explicit calls (classify + bp) | explicit starts | bp fallbacks |"
echo "|---|---|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|"
for scene in "${SCENES[@]}"; do
  for r in $(seq "$RUNS"); do
    for b in "${!BINS[@]}"; do
      "${BINS[$b]}" mesh "$scene" --backprojection incremental --threads 1 --stats "$OUT/s$b-$r.json" >/dev/null
    done
  done
  for b in "${!BINS[@]}"; do
    python3 - "$OUT" "$RUNS" "$scene" "$b" "${BINS[$b]}" <<'PY'
import json, statistics, sys
out, runs, scene, b, name = sys.argv[1], int(sys.argv[2]), sys.argv[3], sys.argv[4], sys.argv[5]
s = [json.load(open(f"{out}/s{b}-{r}.json")) for r in range(1, runs + 1)]
med = lambda f: statistics.median([f(x) for x in s])
t = lambda k: med(lambda x: x["time_breakdown_s"].get(k, 0.0))
x = s[0]
faces = x["s"]
calls = x.get("classified_by_explicit", 0) + x["bp"]["explicit_faces"]
print(f"| {scene} | {name} | {faces} | {med(lambda x: x['time_s']):.3f} | {t('cast'):.3f} | {t('insert'):.3f} | "
      f"{t('classify'):.3f} | {med(lambda x: x['bp_time_s']):.3f} | {med(lambda x: x['bp'].get('classify_time_s', 0.0)):.3f} | "
      f"{med(lambda x: x['time_s'] + x['bp_time_s']):.3f} | {calls} | {x['bp']['explicit_starts']} | {x['bp_fallbacks']} |")
PY
  done
done
