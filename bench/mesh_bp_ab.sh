#!/usr/bin/env bash
# A/B timing of two penumbra binaries on meshing and backprojections on one thread (`mesh
# --threads 1`: time_s = meshing, bp_time_s = backprojections, and the explicit fallbacks), runs
# interleaved A, B, A, B, ... so both see the same machine load; prints medians and B/A ratios.
#   bench/mesh_bp_ab.sh BIN_A BIN_B [SCENE] [RUNS] [EVENTS]
set -euo pipefail
a=$1 b=$2 scene=${3:-builtin:2desks-2chairs} runs=${4:-5} events=${5:-all}
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
for i in $(seq "$runs"); do
  for which in a b; do
    bin=${!which}
    "$bin" mesh "$scene" --threads 1 --events "$events" --stats "$tmp/m.json" >/dev/null 2>&1
    jq -r '[.time_s, .bp_time_s, .bp_fallbacks] | @tsv' "$tmp/m.json" >> "$tmp/mesh_$which"
  done
done
median() { sort -g | awk '{v[NR]=$1} END {print (NR % 2) ? v[(NR+1)/2] : (v[NR/2] + v[NR/2+1]) / 2}'; }
for which in a b; do
  eval "m_$which=$(cut -f1 "$tmp/mesh_$which" | median) bp_$which=$(cut -f2 "$tmp/mesh_$which" | median)"
  eval "fb_$which=$(cut -f3 "$tmp/mesh_$which" | median)"
done
printf '%s, events %s, one thread, %d runs each, medians (s):\n' "$scene" "$events" "$runs"
printf '  meshing          A %.3f  B %.3f  B/A %.3f\n' "$m_a" "$m_b" "$(echo "$m_b / $m_a" | bc -l)"
printf '  backprojections  A %.3f  B %.3f  B/A %.3f\n' "$bp_a" "$bp_b" "$(echo "$bp_b / $bp_a" | bc -l)"
printf '  fallbacks        A %s  B %s\n' "$fb_a" "$fb_b"
