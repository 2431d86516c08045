#!/usr/bin/env bash
# The bake (paper §5.2, Fig. 10c), two binaries in one run: `penumbra bake SCENE --threads 2
# --stats` by A and by B, alternately, RUNS times each, at each --max-error; the medians of the
# bake's own time (bake_s: subdivision, T-junction closing, vertex tables) and of the stages
# before it, B / A, and whether B's .glb equals A's byte for byte.
# usage: bench/bake_ab.sh A B [RUNS] [SCENE] [MAX_ERROR...]
set -euo pipefail
A=$1
B=$2
RUNS=${3:-5}
SCENE=${4:-builtin:2desks-2chairs}
shift $(($# < 4 ? $# : 4))
ERRORS=("$@")
[ ${#ERRORS[@]} -gt 0 ] || ERRORS=(0.005)
OUT=$(mktemp -d)
trap 'rm -rf "$OUT"' EXIT
echo "load average before: $(cut -d' ' -f1-3 /proc/loadavg)"
for e in "${ERRORS[@]}"; do
  for r in $(seq 1 "$RUNS"); do
    for b in A B; do
      bin=$A
      [ $b = B ] && bin=$B
      "$bin" bake "$SCENE" --max-error "$e" --threads 2 --stats "$OUT/$b-$e-$r.json" -o "$OUT/$b-$e.glb" >/dev/null
    done
    if cmp -s "$OUT/A-$e.glb" "$OUT/B-$e.glb"; then echo yes >"$OUT/same-$e-$r"; else echo no >"$OUT/same-$e-$r"; fi
  done
done
echo "load average after: $(cut -d' ' -f1-3 /proc/loadavg)"
python3 - "$OUT" "$RUNS" "$SCENE" "${ERRORS[@]}" <<'PY'
import json, statistics, sys
out, runs, scene, errors = sys.argv[1], int(sys.argv[2]), sys.argv[3], sys.argv[4:]
keys = [("mesh_s", "mesh"), ("bp_s", "backprojections"), ("interp_s", "interpolants"), ("bake_s", "bake")]
print(f"{scene}, --threads 2, median of {runs} runs (s)")
print("| --max-error | binary | triangles | " + " | ".join(k[1] for k in keys) + " | same .glb |")
print("|---:|---|---:|" + "---:|" * (len(keys) + 1))
for e in errors:
    med, tri = {}, {}
    for b in "AB":
        st = [json.load(open(f"{out}/{b}-{e}-{r}.json")) for r in range(1, runs + 1)]
        med[b] = {k: statistics.median(s[k] for s in st) for k, _ in keys}
        tri[b] = st[0]["triangles"]
    same = all(open(f"{out}/same-{e}-{r}").read().strip() == "yes" for r in range(1, runs + 1))
    for b in "AB":
        print(f"| {e} | {b} | {tri[b]:,} | " + " | ".join(f"{med[b][k]:.3f}" for k, _ in keys) +
              f" | {'yes' if same else 'NO'} |")
    print(f"| {e} | B / A | | " + " | ".join(f"{med['B'][k] / med['A'][k]:.2f}" for k, _ in keys) + " | |")
PY
