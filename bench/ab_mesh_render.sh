#!/usr/bin/env bash
# A/B timing of two penumbra binaries on meshing (`mesh`: meshing, backprojection) and mesh
# rendering (`render --method mesh`: its render_s), runs interleaved A, B, A, B, ... so both see
# the same machine load; prints the medians and the B/A ratios.
#   bench/ab_mesh_render.sh BIN_A BIN_B [SCENE] [RUNS] [SIZE] [EVENTS]
# EVENTS (default: the binaries' own default) is the mesh command's --events list: binaries
# with different event classes are compared on the classes both compute. `render --method mesh`
# meshes with MeshingOptions' defaults (D0, emitter and non-emitter EV).
set -euo pipefail
a=$1 b=$2 scene=${3:-builtin:2desks-2chairs} runs=${4:-5} size=${5:-256} events=${6:-}
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
for i in $(seq "$runs"); do
  for which in a b; do
    bin=${!which}
    "$bin" mesh "$scene" --threads 2 ${events:+--events "$events"} --stats "$tmp/m.json" >/dev/null 2>&1
    jq -r '[.time_s, .bp_time_s] | @tsv' "$tmp/m.json" >> "$tmp/mesh_$which"
    "$bin" render "$scene" --method mesh --width "$size" --height "$size" --threads 2 --stats "$tmp/r.json" \
      -o "$tmp/r.exr" >/dev/null 2>&1
    jq -r '.render_s' "$tmp/r.json" >> "$tmp/render_$which"
  done
done
median() { sort -g | awk '{v[NR]=$1} END {print (NR % 2) ? v[(NR+1)/2] : (v[NR/2] + v[NR/2+1]) / 2}'; }
for which in a b; do  # every run, in order, for judging the noise
  echo "$which mesh: $(cut -f1 "$tmp/mesh_$which" | tr '\n' ' ')"
  echo "$which render: $(tr '\n' ' ' < "$tmp/render_$which")"
done
for which in a b; do
  eval "m_$which=$(cut -f1 "$tmp/mesh_$which" | median) bp_$which=$(cut -f2 "$tmp/mesh_$which" | median) r_$which=$(median < "$tmp/render_$which")"
done
printf '%s, %d runs each, events %s, medians (s):\n' "$scene" "$runs" "${events:-default}"
printf '  meshing         A %.3f  B %.3f  B/A %.3f\n' "$m_a" "$m_b" "$(echo "$m_b / $m_a" | bc -l)"
printf '  backprojection  A %.3f  B %.3f  B/A %.3f\n' "$bp_a" "$bp_b" "$(echo "$bp_b / $bp_a" | bc -l)"
printf '  mesh render     A %.3f  B %.3f  B/A %.3f\n' "$r_a" "$r_b" "$(echo "$r_b / $r_a" | bc -l)"
