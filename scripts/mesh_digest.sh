#!/usr/bin/env bash
# Digest of the mesh content (receivers, edges with generators, faces with classes and
# backprojections; no timings) of every built-in scene and every model in ../shared/scenes,
# under the default events, all events and the explicit backprojection. Used to show that a
# refactoring leaves the mesh unchanged: run it before and after, and diff the outputs.
#   scripts/mesh_digest.sh [PENUMBRA] > digest.txt      (PENUMBRA defaults to build/penumbra)
set -euo pipefail
cd "$(dirname "$0")/.."
bin=${1:-build/penumbra}
shared=${PENUMBRA_SHARED:-../shared}
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
scenes=(builtin:simple builtin:table builtin:desk builtin:desk-chair builtin:2desks builtin:2desks-2chairs
        builtin:cornell builtin:office-1)
if [ -d "$shared/scenes" ]; then
  for f in "$shared"/scenes/peer-models/*.obj "$shared"/scenes/interior/interior.json; do
    [ -e "$f" ] && scenes+=("$f")
  done
fi
digest() {  # scene, then extra options; prints "scene options sha256"
  local s=$1; shift
  "$bin" mesh "$s" --threads 1 -o "$tmp/m.json" "$@" >/dev/null 2>"$tmp/err" || { echo "$s $* FAILED: $(head -1 "$tmp/err")"; return; }
  # The mesh without its statistics block (timings; counts are in the content anyway).
  echo "$(basename "$s") ${*:-default} $(jq -S -c 'del(.stats)' "$tmp/m.json" | sha256sum | cut -c1-16)"
}
for s in "${scenes[@]}"; do
  digest "$s"
  digest "$s" --events all
  case "$s" in *interior*|*office*|*2desks*|*desk-chair*) ;; *) digest "$s" --backprojection explicit ;; esac
done
