#!/usr/bin/env bash
# The Cornell box against pbrt-v3's render of it (../shared/references, README there): each
# method at its spp, 512x512, box filter, compared with `penumbra compare --exclude-emitters`
# (light pixels and their neighbours left out). Prints one line per method: time, samples taken,
# relative RMSE.
# usage: bench/render_pbrt_reference.sh [BIN] [OUTDIR] ["method:spp ..."]
set -euo pipefail
BIN=${1:-build/penumbra}
OUT=${2:-/tmp/penumbra-pbrt-ref}
RUNS=${3:-"explicit:64 mesh:64 mc:1024 mc:64"}
REF=$(cd "$(dirname "$0")/../.." && pwd)/shared/references
mkdir -p "$OUT"
printf "%-10s %6s %10s %14s %14s\n" method spp render_s samples_taken relative_rmse
for run in $RUNS; do
  m=${run%%:*} n=${run##*:}
  "$BIN" render "$REF/cornell.json" --method "$m" --spp "$n" --width 512 --height 512 --threads 2 \
    --stats "$OUT/$m-$n.json" -o "$OUT/$m-$n.exr" >/dev/null
  c=$("$BIN" compare "$OUT/$m-$n.exr" "$REF/cornell-pbrt-v3-512px-1024spp.exr" --exclude-emitters "$REF/cornell.json")
  python3 - "$OUT/$m-$n.json" "$c" "$m" "$n" <<'PY'
import json, sys
s = json.load(open(sys.argv[1])); c = json.loads(sys.argv[2])
print("%-10s %6s %10.1f %14.2f %13.3f%%" % (sys.argv[3], sys.argv[4], s["render_s"], s["samples_taken"], 100 * c["relative_rmse"]))
PY
done
