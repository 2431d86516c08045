#!/usr/bin/env bash
# The moving light (paper §5.2), two binaries in one run: `penumbra animate --method mesh` of each
# scene by A and by B, alternately, RUNS times each; per binary the median over runs of each
# phase's mean over FRAMES frames (ms), the process CPU time per frame, and B / A. Frames are
# written as EXR (cheap) and compared: "same" says whether B's frames equal A's bit for bit.
# usage: bench/animate_ab.sh A B [RUNS] [FRAMES] [SIZE] [SPP] [SCENES...]
set -euo pipefail
A=$1
B=$2
RUNS=${3:-3}
FRAMES=${4:-60}
SIZE=${5:-512}
SPP=${6:-1}
shift $(($# < 6 ? $# : 6))
SCENES=("$@")
[ ${#SCENES[@]} -gt 0 ] || SCENES=(builtin:table builtin:2desks-2chairs)
PATH_OFFSETS=${PATH_OFFSETS:-"-0.5,-0.3,0;0.5,0.3,0"}
OUT=$(mktemp -d)
trap 'rm -rf "$OUT"' EXIT
echo "load average before: $(cut -d' ' -f1-3 /proc/loadavg)"
i=0
for s in "${SCENES[@]}"; do
  for r in $(seq 1 "$RUNS"); do
    for b in A B; do
      bin=$A
      [ $b = B ] && bin=$B
      mkdir -p "$OUT/$b$i"
      "$bin" animate "$s" --path "$PATH_OFFSETS" --frames "$FRAMES" --method mesh --spp "$SPP" --width "$SIZE" \
        --height "$SIZE" --threads 2 --stats "$OUT/$b$i-$r.json" -o "$OUT/$b$i/f-%04d.exr" >/dev/null
    done
    same=yes
    for f in "$OUT"/A$i/*.exr; do cmp -s "$f" "$OUT/B$i/$(basename "$f")" || same=no; done
    echo "$same" >"$OUT/same$i-$r"
    rm -f "$OUT"/A$i/*.exr "$OUT"/B$i/*.exr
  done
  i=$((i + 1))
done
echo "load average after: $(cut -d' ' -f1-3 /proc/loadavg)"
python3 - "$OUT" "$RUNS" "$FRAMES" "$SIZE" "$SPP" "${SCENES[@]}" <<'PY'
import json, statistics, sys
out, runs, frames, size, spp, scenes = sys.argv[1], int(sys.argv[2]), sys.argv[3], sys.argv[4], sys.argv[5], sys.argv[6:]
print(f"{size}x{size}, {spp} spp, mesh, 2 threads, mean over {frames} frames per run, median of {runs} runs (ms)")
phases = [("wedges_s", "wedges"), ("cast_s", "cast"), ("insert_s", "insert"), ("eee_s", "eee"), ("backprojection_s", "bp"),
          ("receivers_s", "rest"), ("shading_s", "shading"), ("total_without_writing_s", "frame"),
          ("cpu_without_writing_s", "CPU/frame")]
print("| scene | binary | " + " | ".join(p[1] for p in phases) + " | fps | same frames |")
print("|---|---|" + "---:|" * (len(phases) + 2))
for i, s in enumerate(scenes):
    med = {}
    for b in "AB":
        runs_ = [json.load(open(f"{out}/{b}{i}-{r}.json"))["mean"] for r in range(1, runs + 1)]
        med[b] = {k: 1e3 * statistics.median(m.get(k, 0.0) for m in runs_) for k, _ in phases}
    same = all(open(f"{out}/same{i}-{r}").read().strip() == "yes" for r in range(1, runs + 1))
    for b in "AB":
        m = med[b]
        print(f"| {s} | {b} | " + " | ".join(f"{m[k]:.1f}" for k, _ in phases) +
              f" | {1e3 / m['total_without_writing_s']:.1f} | {'yes' if same else 'NO'} |")
    ratio = {k: (med['B'][k] / med['A'][k] if med['A'][k] > 0 else float('nan')) for k, _ in phases}
    print(f"| {s} | B / A | " + " | ".join(f"{ratio[k]:.2f}" for k, _ in phases) + " | | |")
PY
