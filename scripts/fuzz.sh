#!/usr/bin/env bash
# Builds the libFuzzer targets (fuzz/, clang, ASan + UBSan) in build-fuzz/ and runs one of them,
# or each in turn, for SECONDS each:
#   scripts/fuzz.sh fuzz_obj|fuzz_json|fuzz_mesh|all SECONDS [extra libFuzzer flags]
# Seed corpora are made at run time from ../shared/scenes, ../shared/references, tests/data and
# the JSON examples in docs/SCENES.md (never committed); the growing corpus is kept in
# build-fuzz/corpus/TARGET between runs. A crash, leak, timeout or sanitizer report leaves its
# input in build-fuzz/artifacts/ and makes the script exit non-zero: turn it into a test.
# With -fork=1 -ignore_crashes=1 a long campaign goes on past findings (each kept in artifacts/).
# PENUMBRA_FUZZ_BUILD=DIR builds and runs in DIR instead of build-fuzz (a campaign can keep its
# binary while the code changes in another build directory).
set -euo pipefail
cd "$(dirname "$0")/.."
target="${1:?usage: scripts/fuzz.sh fuzz_obj|fuzz_json|fuzz_mesh|all SECONDS}"
seconds="${2:?usage: scripts/fuzz.sh TARGET SECONDS}"
shift 2
B="${PENUMBRA_FUZZ_BUILD:-build-fuzz}"
cmake -S fuzz -B $B -DCMAKE_CXX_COMPILER=clang++ >/dev/null
cmake --build $B -j"$(nproc)" >/dev/null
shared=../shared

seed_obj() {  # OBJ text, then "%%MTL" and the MTL text when there is one
  local d="$1"; mkdir -p "$d"
  for obj in "$shared"/scenes/*/*.obj "$shared"/references/*.obj tests/data/*.obj; do
    [ -f "$obj" ] || continue
    [ "$(stat -c %s "$obj")" -le 16384 ] || continue
    local mtl="${obj%.obj}.mtl" out="$d/$(basename "$(dirname "$obj")")-$(basename "$obj")"
    sed 's/^mtllib .*/mtllib scene.mtl/' "$obj" >"$out"
    if [ -f "$mtl" ]; then printf '\n%%%%MTL\n' >>"$out"; cat "$mtl" >>"$out"; fi
  done
}
seed_json() {  # JSON scene, then "%%OBJ" and the OBJ it names (renamed part.obj)
  local d="$1"; mkdir -p "$d"
  local i=0
  for js in "$shared"/references/*.json tests/data/*.json; do
    [ -f "$js" ] || continue
    local obj; obj=$(grep -o '"obj": *"[^"]*"' "$js" | head -1 | sed 's/.*"\([^"]*\)"$/\1/') || true
    local out="$d/$(basename "$js")"
    sed 's/"obj": *"[^"]*"/"obj": "part.obj"/' "$js" >"$out"
    if [ -n "$obj" ] && [ -f "$(dirname "$js")/$obj" ]; then
      printf '\n%%%%OBJ\n' >>"$out"; sed '/^mtllib/d' "$(dirname "$js")/$obj" >>"$out"
    fi
  done
  # every ```json block of docs/SCENES.md
  awk -v d="$d" '/^```json/{f=1; n++; next} /^```/{f=0} f{print > (d "/doc-" n ".json")}' docs/SCENES.md
}
seed_mesh() {  # a few byte strings: each outline and scale with segments, ellipses, conics
  local d="$1"; mkdir -p "$d"
  for k in 0 1 2 3 4; do
    printf "\\x$(printf %02x $k)\\x06\\x00\\x00\\x00\\x11\\x00\\xee\\x01\\x00\\x1f\\x00\\xf1\\x03\\x00\\x55\\x40\\x00\\x40\\x00\\x04\\x00\\x66\\x80\\x00\\x05\\x00\\x77\\x40\\x00\\x30\\x00\\x10\\x00\\x70\\x00\\x02\\x00\\x03\\x05" >"$d/seed-$k"
  done
}

run() {
  # PENUMBRA_FUZZ_SEGMENTS=1 (fuzz_mesh, segments only) keeps a corpus and log of its own.
  local t="$1" name="$1${PENUMBRA_FUZZ_SEGMENTS:+_segments}"; shift
  local seeds="$B/seeds/$name" corpus="$B/corpus/$name"
  rm -rf "$seeds"; mkdir -p "$corpus" "$B/artifacts"
  case "$t" in
    fuzz_obj) seed_obj "$seeds" ;;
    fuzz_json) seed_json "$seeds" ;;
    fuzz_mesh) seed_mesh "$seeds" ;;
    *) echo "fuzz.sh: unknown target '$t'" >&2; exit 2 ;;
  esac
  echo "fuzz.sh: $name for ${seconds}s ($(ls "$seeds" | wc -l) seeds, $(ls "$corpus" | wc -l) in corpus)" >&2
  local log="$B/logs/$name.log" rc=0
  mkdir -p "$B/logs"
  # fuzz_mesh reads at most 3 + 48 x 18 = 867 bytes (fuzz/fuzz_mesh.cpp: 48 curves of at most
  # 18 bytes): mutations of a longer input's tail would be executions that test nothing new.
  local max_len=16384
  [ "$t" != fuzz_mesh ] || max_len=1024
  # Two frames of each allocation's stack (ASan's default is 30): recording them on every
  # malloc was a sixth of fuzz_mesh's time. Reports are unchanged; replaying an artifact
  # (build-fuzz/TARGET FILE) shows the full allocation and free stacks.
  ASAN_OPTIONS=detect_leaks=1:malloc_context_size=2 UBSAN_OPTIONS=print_stacktrace=1 \
    "$B/$t" -max_total_time="$seconds" -timeout=10 -rss_limit_mb=2048 -max_len="$max_len" \
    -print_final_stats=1 -artifact_prefix="$B/artifacts/$name-" "$@" "$corpus" "$seeds" 2>"$log" || rc=$?
  if [ $rc -ne 0 ]; then
    tail -n 60 "$log" >&2
    echo "fuzz.sh: $name FAILED (exit $rc); full log $log, input in $B/artifacts/" >&2
    return $rc
  fi
  # Executions: libFuzzer's final count, or under -fork the last total of the parent's "#N:" lines.
  local runs
  runs=$(grep -o 'stat::number_of_executed_units: [0-9]*' "$log" | grep -o '[0-9]*$' | awk '{s += $1} END {print s + 0}')
  [ "$runs" != 0 ] || runs=$(grep -o '^#[0-9]*: cov' "$log" | tail -1 | tr -dc 0-9)
  echo "fuzz.sh: $name ok: ${runs:-0} executions, corpus $(ls "$corpus" | wc -l), $(ls "$B/artifacts" | grep -c "^$name-") artifacts (log $log)" >&2
}

if [ "$target" = all ]; then
  status=0
  for t in fuzz_obj fuzz_json fuzz_mesh; do run "$t" "$@" || status=1; done
  exit $status
else
  run "$target" "$@"
fi
