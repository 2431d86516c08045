#!/usr/bin/env bash
# Benchmark: exact explicit render vs Monte Carlo at 16/64/256 spp on one scene, with each
# mc image's RMSE against the exact one, all in one run so the ratios share the machine's state.
# Usage: bench/render_explicit_vs_mc.sh [SCENE] [SIZE] [THREADS]   (defaults: builtin:2desks-2chairs 512 2)
set -euo pipefail
cd "$(dirname "$0")/.."
SCENE=${1:-builtin:2desks-2chairs}
SIZE=${2:-512}
THREADS=${3:-2}
BIN=${PENUMBRA_BIN:-build/penumbra}
OUT=$(mktemp -d)
trap 'rm -rf "$OUT"' EXIT
field() { python3 -c "import json,sys; print(json.load(open(sys.argv[1]))[sys.argv[2]])" "$1" "$2"; }
common=(--width "$SIZE" --height "$SIZE" --threads "$THREADS" --quantity irradiance)

"$BIN" render "$SCENE" --method explicit "${common[@]}" -o "$OUT/explicit.exr" --stats "$OUT/explicit.json" >/dev/null
"$BIN" render "$SCENE" --method primary "${common[@]}" -o "$OUT/primary.exr" --stats "$OUT/primary.json" >/dev/null
t_ex=$(field "$OUT/explicit.json" render_s)
echo "scene $SCENE, ${SIZE}x${SIZE}, $THREADS threads, $(date -u +%F)"
echo
echo "| method | spp | render s | time / explicit | RMSE vs explicit | relative RMSE |"
echo "|---|---|---|---|---|---|"
printf "| primary rays only | – | %.3f | %.3f | – | – |\n" "$(field "$OUT/primary.json" render_s)" \
  "$(python3 -c "print($(field "$OUT/primary.json" render_s)/$t_ex)")"
printf "| explicit (exact) | – | %.3f | 1 | 0 | 0 |\n" "$t_ex"
for spp in 16 64 256; do
  "$BIN" render "$SCENE" --method mc --spp "$spp" "${common[@]}" -o "$OUT/mc$spp.exr" --stats "$OUT/mc$spp.json" >/dev/null
  "$BIN" compare "$OUT/mc$spp.exr" "$OUT/explicit.exr" >"$OUT/cmp$spp.json"
  t=$(field "$OUT/mc$spp.json" render_s)
  printf "| mc | %d | %.3f | %.3f | %.4g | %.4f |\n" "$spp" "$t" "$(python3 -c "print($t/$t_ex)")" \
    "$(field "$OUT/cmp$spp.json" rmse)" "$(field "$OUT/cmp$spp.json" relative_rmse)"
done
