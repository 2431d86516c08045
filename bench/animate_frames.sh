#!/usr/bin/env bash
# The moving light (paper §5.2): `penumbra animate --method mesh` per-frame phase means over
# FRAMES frames (the light moved by PATH), SIZE x SIZE, SPP samples per pixel, 2 threads, for
# each scene; beside it, in the same run, `penumbra render --method mesh` of the same scene (all
# from scratch: load, tracer, meshing, backprojections, primary rays, shading) and the ratio.
# Also the process CPU time per frame (all threads), which machine load does not inflate as
# much as wall time, and the load average before and after.
# usage: bench/animate_frames.sh [BIN] [FRAMES] [SIZE] [SPP] [SCENES...]
set -euo pipefail
BIN=${1:-build/penumbra}
FRAMES=${2:-60}
SIZE=${3:-512}
SPP=${4:-1}
shift $(( $# < 4 ? $# : 4 ))
SCENES=("$@")
[ ${#SCENES[@]} -gt 0 ] || SCENES=(builtin:table builtin:desk builtin:2desks-2chairs builtin:office-3)
PATH_OFFSETS=${PATH_OFFSETS:-"-0.5,-0.3,0;0.5,0.3,0"}
OUT=$(mktemp -d)
trap 'rm -rf "$OUT"' EXIT
echo "load average before: $(cut -d' ' -f1-3 /proc/loadavg)"
i=0
for s in "${SCENES[@]}"; do
  "$BIN" animate "$s" --path "$PATH_OFFSETS" --frames "$FRAMES" --method mesh --spp "$SPP" --width "$SIZE" --height "$SIZE" \
    --threads 2 --stats "$OUT/a$i.json" -o "$OUT/f$i-%04d.png" >/dev/null
  rm -f "$OUT"/f$i-*.png
  "$BIN" render "$s" --method mesh --spp "$SPP" --width "$SIZE" --height "$SIZE" --threads 2 \
    --stats "$OUT/r$i.json" -o "$OUT/r$i.png" >/dev/null
  i=$((i + 1))
done
echo "load average after: $(cut -d' ' -f1-3 /proc/loadavg)"
python3 - "$OUT" "$FRAMES" "$SIZE" "$SPP" "${SCENES[@]}" <<'PY'
import json, sys
out, frames, size, spp, scenes = sys.argv[1], sys.argv[2], sys.argv[3], sys.argv[4], sys.argv[5:]
print(f"{size}x{size}, {spp} spp, mesh, 2 threads, mean over {frames} frames (ms; writing excluded from 'frame')")
print("| scene | faces (mean) | wedges | cast | insert | backprojection | shading | rest | frame | fps | CPU ms/frame | writing | render from scratch | render / frame |")
print("|---|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|")
for i, s in enumerate(scenes):
    a = json.load(open(f"{out}/a{i}.json"))
    r = json.load(open(f"{out}/r{i}.json"))
    m = a["mean"]
    ms = lambda k: 1e3 * m[k]
    faces = sum(f["mesh"]["faces"] for f in a["per_frame"]) / len(a["per_frame"])
    rest = ms("move_s") + ms("receivers_s") + 1e3 * m.get("unmoved_lights_s", 0.0)
    frame = ms("total_without_writing_s")
    print(f"| {s} | {faces:.0f} | {ms('wedges_s'):.1f} | {ms('cast_s'):.1f} | {ms('insert_s'):.1f} | "
          f"{ms('backprojection_s'):.1f} | {ms('shading_s'):.1f} | {rest:.1f} | {frame:.1f} | {1e3 / frame:.1f} | "
          f"{ms('cpu_without_writing_s'):.1f} | {ms('writing_s'):.1f} | {1e3 * r['time_s']:.0f} | {1e3 * r['time_s'] / frame:.2f} |")
PY
