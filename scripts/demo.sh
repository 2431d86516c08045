#!/usr/bin/env bash
# Set-up, build, and the main job on a built-in scene: an exact soft-shadow render of the
# Cornell box (the exact visible part of the light at every pixel's point, then Eq. 1).
set -euo pipefail
cd "$(dirname "$0")/.."
scripts/setup.sh
scripts/build.sh
mkdir -p out
# 16 adaptive samples per pixel (anti-aliased edges) keep the demo near a minute on 2 cores;
# `render` alone defaults to 64.
build/penumbra render builtin:cornell --method explicit --width 512 --height 512 --spp 16 -o out/cornell.png --stats out/cornell-stats.json
echo "exact render: $(pwd)/out/cornell.png (timings: $(pwd)/out/cornell-stats.json)"
