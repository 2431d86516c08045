#!/usr/bin/env bash
# Benchmark: the complete-mesh targets on builtin:2desks-2chairs (docs/BENCHMARKS.md).
#  1. the complete mesh (--events all) with its incremental backprojections, one thread:
#     meshing time_s + bp_time_s from --stats (wall), and the command's user + system CPU (the
#     whole process: loading, grid, meshing, backprojections), median of RUNS runs (target <= 1 s);
#  2. the 512^2 image through the mesh, meshing and backprojections included, against Monte
#     Carlo at 64 spp (both at their defaults: 64 spp, the mesh adaptive), one thread, A B A B
#     interleaved: wall and user CPU of each command, the median of the per-run ratios (target
#     <= 1);
#  3. the mesh image (incremental lists, 1 spp, not adaptive) against the explicit one: relative
#     RMSE from `penumbra compare` (target <= 1e-5).
# Usage: bench/complete_mesh_targets.sh [RUNS]   (default 3; PENUMBRA_BIN overrides build/penumbra)
set -euo pipefail
cd "$(dirname "$0")/.."
RUNS=${1:-3}
BIN=${PENUMBRA_BIN:-build/penumbra}
S=builtin:2desks-2chairs
OUT=$(mktemp -d)
trap 'rm -rf "$OUT"' EXIT
echo "$(date -u '+%F %T') load $(cut -d' ' -f1-3 /proc/loadavg); $BIN"
for r in $(seq "$RUNS"); do
  /usr/bin/time -f "%e %U %S" -o "$OUT/m$r.time" \
    "$BIN" mesh "$S" --events all --backprojection incremental --threads 1 --stats "$OUT/m$r.json" >/dev/null
  for m in mesh mc; do
    /usr/bin/time -f "%e %U" -o "$OUT/$m$r.time" "$BIN" render "$S" --method "$m" --width 512 --height 512 \
      --threads 1 -o "$OUT/$m$r.exr" >/dev/null
  done
done
"$BIN" render "$S" --method explicit --width 512 --height 512 --spp 1 --no-adaptive --threads 1 \
  --quantity irradiance -o "$OUT/explicit.exr" >/dev/null
"$BIN" render "$S" --method mesh --backprojection incremental --width 512 --height 512 --spp 1 --no-adaptive \
  --threads 1 --quantity irradiance -o "$OUT/mesh1.exr" >/dev/null
"$BIN" compare "$OUT/mesh1.exr" "$OUT/explicit.exr" >"$OUT/compare.txt"
echo "load at the end $(cut -d' ' -f1-3 /proc/loadavg)"
python3 - "$OUT" "$RUNS" <<'PY'
import json, statistics, sys
out, runs = sys.argv[1], int(sys.argv[2])
med = statistics.median
m = [json.load(open(f"{out}/m{r}.json")) for r in range(1, runs + 1)]
tot = [x["time_s"] + x["bp_time_s"] for x in m]
print(f"1. mesh + backprojections, one thread: {', '.join(f'{t:.3f}' for t in tot)} s; median {med(tot):.3f} s "
      f"(meshing {med(x['time_s'] for x in m):.3f}, backprojections {med(x['bp_time_s'] for x in m):.3f}, "
      f"fallbacks {m[0]['bp_fallbacks']}); target <= 1 s: {'met' if med(tot) <= 1 else 'NOT met'}")
mc_ = [tuple(map(float, open(f"{out}/m{r}.time").read().split())) for r in range(1, runs + 1)]
cpu = [u + s for _, u, s in mc_]
print(f"   the mesh command's CPU (user + sys): {', '.join(f'{c:.3f}' for c in cpu)} s; median {med(cpu):.3f} s "
      f"(wall {', '.join(f'{w:.2f}' for w, _, _ in mc_)} s)")
t = {k: [tuple(map(float, open(f"{out}/{k}{r}.time").read().split())) for r in range(1, runs + 1)] for k in ("mesh", "mc")}
rw = [a[0] / b[0] for a, b in zip(t["mesh"], t["mc"])]
ru = [a[1] / b[1] for a, b in zip(t["mesh"], t["mc"])]
for k in ("mesh", "mc"):
    print(f"2. render --method {k} 512x512, one thread: wall {', '.join(f'{w:.2f}' for w, _ in t[k])} s, "
          f"user {', '.join(f'{u:.2f}' for _, u in t[k])} s")
print(f"   mesh / mc per run: wall {', '.join(f'{x:.2f}' for x in rw)} (median {med(rw):.2f}), "
      f"user {', '.join(f'{x:.2f}' for x in ru)} (median {med(ru):.2f}); target <= 1: "
      f"{'met' if med(ru) <= 1 and med(rw) <= 1 else 'NOT met'}")
print("3. mesh (incremental, 1 spp) against explicit, 512x512: " + open(f"{out}/compare.txt").read().strip())
PY
