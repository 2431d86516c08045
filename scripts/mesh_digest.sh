#!/usr/bin/env bash
# Digest of the mesh content (receivers, edges with generators, faces with classes and
# backprojections; no timings) of every built-in scene and every model in ../shared/scenes.
# Used to show that a refactoring leaves the mesh unchanged: run it with the binaries before and
# after, and diff the outputs (docs/BENCHMARKS.md, "Mesh content before and after").
#   scripts/mesh_digest.sh [PENUMBRA] > digest.txt      (PENUMBRA defaults to build/penumbra)
# MESH_DIGEST_EVENTS=LIST digests every scene with --events LIST (incremental and explicit
# backprojections) instead of the binary's default and --events all, so that binaries with
# different event classes are compared on the classes both compute. MESH_DIGEST_KEEP=DIR keeps
# each mesh file there (DIR/SCENE.OPTIONS.json) for diffing the ones whose digests differ.
set -euo pipefail
cd "$(dirname "$0")/.."
bin=$(realpath "${1:-build/penumbra}")
shared=${PENUMBRA_SHARED:-../shared}
keep=${MESH_DIGEST_KEEP:-}
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
[ -n "$keep" ] && mkdir -p "$keep"
scenes=(builtin:simple builtin:table builtin:desk builtin:desk-chair builtin:2desks builtin:2desks-2chairs
        builtin:cornell builtin:office-1)
if [ -d "$shared/scenes" ]; then
  for f in "$shared"/scenes/peer-models/*.obj "$shared"/scenes/interior/interior.json; do
    [ -e "$f" ] && scenes+=("$f")
  done
fi
digest() {  # scene, then extra options; prints "scene options sha256"
  local s=$1; shift
  local name opts
  name=$(basename "$s"); opts=$(echo "${*:-default}" | tr -d ' -' | tr ',' '+')
  "$bin" mesh "$s" --threads 1 -o "$tmp/m.json" "$@" >/dev/null 2>"$tmp/err" || { echo "$name ${*:-default} FAILED: $(head -1 "$tmp/err")"; return 0; }
  # The mesh without its statistics block (timings; counts are in the content anyway).
  jq -S -c 'del(.stats)' "$tmp/m.json" > "$tmp/c.json"
  echo "$name ${*:-default} $(sha256sum < "$tmp/c.json" | cut -c1-16)"
  [ -n "$keep" ] && cp "$tmp/c.json" "$keep/$name.$opts.json"
  return 0
}
for s in "${scenes[@]}"; do
  if [ -n "${MESH_DIGEST_EVENTS:-}" ]; then
    digest "$s" --events "$MESH_DIGEST_EVENTS"
  else
    digest "$s"
    digest "$s" --events all
  fi
  case "$s" in
    *interior*|*office*|*2desks*|*desk-chair*) ;;
    *) if [ -n "${MESH_DIGEST_EVENTS:-}" ]; then digest "$s" --events "$MESH_DIGEST_EVENTS" --backprojection explicit
       else digest "$s" --backprojection explicit; fi ;;
  esac
done
