#!/usr/bin/env bash
# A/B timing of the explicit backprojection of two penumbra binaries, one thread, interleaved
# A, B, A, B, ... runs (same machine load), medians. Two workloads of `mesh SCENE --events EVENTS`:
# `--backprojection explicit` (every face computed explicitly: bp_time_s / explicit_faces is the
# cost of one call) and `--backprojection incremental` (the explicit starts and fallbacks of the
# incremental path).
#   bench/explicit_ab.sh BIN_A BIN_B [SCENE] [RUNS] [EVENTS]
set -euo pipefail
a=$1 b=$2 scene=${3:-builtin:2desks-2chairs} runs=${4:-5} events=${5:-d0,emitter-ev}
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
for i in $(seq "$runs"); do
  for method in explicit incremental; do
    for which in a b; do
      bin=${!which}
      "$bin" mesh "$scene" --threads 1 --events "$events" --backprojection "$method" --stats "$tmp/m.json" >/dev/null 2>&1
      jq -r '[.time_s, .bp_time_s, .bp.explicit_faces] | @tsv' "$tmp/m.json" >> "$tmp/${method}_$which"
    done
  done
done
median() { sort -g | awk '{v[NR]=$1} END {print (NR % 2) ? v[(NR+1)/2] : (v[NR/2] + v[NR/2+1]) / 2}'; }
printf '%s, events %s, one thread, %d interleaved runs each, medians:\n' "$scene" "$events" "$runs"
for method in explicit incremental; do
  for which in a b; do
    eval "m_$which=$(cut -f1 "$tmp/${method}_$which" | median) bp_$which=$(cut -f2 "$tmp/${method}_$which" | median)"
    eval "n_$which=$(cut -f3 "$tmp/${method}_$which" | median)"
  done
  printf '  %-11s meshing A %.3f B %.3f s | backprojections A %.3f B %.3f s, B/A %.3f | explicit calls A %s B %s' \
    "$method" "$m_a" "$m_b" "$bp_a" "$bp_b" "$(echo "$bp_b / $bp_a" | bc -l)" "$n_a" "$n_b"
  if [ "$method" = explicit ]; then
    printf ', per call A %.3f B %.3f ms' "$(echo "1000 * $bp_a / $n_a" | bc -l)" "$(echo "1000 * $bp_b / $n_b" | bc -l)"
  fi
  printf '\n'
done
