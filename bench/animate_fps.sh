#!/usr/bin/env bash
# The moving light's frame rate (paper §5.2; the targets of docs/BENCHMARKS.md): one command that
# runs `penumbra animate --method mesh` of SCENE for FRAMES frames, the light moved from
# (-0.5, -0.3, 0) to (+0.5, +0.3, 0), 512x512, 1 sample per pixel, 2 threads, frames written as
# EXR and excluded from the timing, and prints the frames per second and the mean time per frame
# by phase (ms), the process CPU time per frame and the machine's load before and after.
# RUNS > 1 repeats the animation and prints each run's fps and the medians.
# usage: bench/animate_fps.sh [BIN] [SCENE] [FRAMES] [RUNS]
#   e.g. bench/animate_fps.sh build/penumbra builtin:table 60
#        bench/animate_fps.sh build/penumbra builtin:2desks-2chairs 60 3
# SIZE, SPP, THREADS and PATH_OFFSETS (environment) override the defaults.
set -euo pipefail
BIN=${1:-build/penumbra}
SCENE=${2:-builtin:table}
FRAMES=${3:-60}
RUNS=${4:-1}
SIZE=${SIZE:-512}
SPP=${SPP:-1}
THREADS=${THREADS:-2}
PATH_OFFSETS=${PATH_OFFSETS:-"-0.5,-0.3,0;0.5,0.3,0"}
OUT=$(mktemp -d)
trap 'rm -rf "$OUT"' EXIT
echo "load average before: $(cut -d' ' -f1-3 /proc/loadavg)"
for r in $(seq 1 "$RUNS"); do
  "$BIN" animate "$SCENE" --path "$PATH_OFFSETS" --frames "$FRAMES" --method mesh --spp "$SPP" --width "$SIZE" \
    --height "$SIZE" --threads "$THREADS" --stats "$OUT/s$r.json" -o "$OUT/f-%04d.exr" >/dev/null
  rm -f "$OUT"/f-*.exr
done
echo "load average after: $(cut -d' ' -f1-3 /proc/loadavg)"
python3 - "$OUT" "$RUNS" "$SCENE" "$FRAMES" "$SIZE" "$SPP" "$THREADS" <<'PY'
import json, statistics, sys
out, runs, scene, frames, size, spp, threads = sys.argv[1], int(sys.argv[2]), *sys.argv[3:]
stats = [json.load(open(f"{out}/s{r}.json")) for r in range(1, runs + 1)]
# Phases of a frame (FrameStats): meshing (wedges, cast, insert, the EEE surfaces), the faces'
# backprojections and classes, the rest of the mesh method (receiver records, emitter-plane
# traces, face index), shading the cached primary hits; "frame" is their sum, writing excluded.
phases = [("wedges_s", "wedges"), ("cast_s", "cast"), ("insert_s", "insert"), ("eee_s", "eee"),
          ("backprojection_s", "backprojection"), ("receivers_s", "rest"), ("shading_s", "shading"),
          ("total_without_writing_s", "frame"), ("cpu_without_writing_s", "CPU/frame"), ("writing_s", "writing")]
med = {k: 1e3 * statistics.median(s["mean"].get(k, 0.0) for s in stats) for k, _ in phases}
fps = [1.0 / s["mean"]["total_without_writing_s"] for s in stats]
faces = statistics.median(sum(f["mesh"]["faces"] for f in s["per_frame"]) / len(s["per_frame"]) for s in stats)
print(f"{scene}: {size}x{size}, {spp} spp, mesh, {threads} threads, mean over {frames} frames"
      f"{f', median of {runs} runs' if runs > 1 else ''}; mean faces {faces:.0f}")
if runs > 1:
    print("fps per run: " + " ".join(f"{x:.1f}" for x in fps))
print("ms per frame: " + ", ".join(f"{name} {med[k]:.1f}" for k, name in phases))
print(f"fps (writing excluded): {statistics.median(fps):.1f}")
PY
