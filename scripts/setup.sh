#!/usr/bin/env bash
# Installs penumbra's build dependencies from Debian 12 packages (idempotent; run as root).
# Only missing packages are installed; apt-get update runs once when something is missing.
set -euo pipefail
PKGS=(build-essential cmake g++ libembree-dev libtbb-dev libcgal-dev libboost-dev libgmp-dev libmpfr-dev
      libeigen3-dev libtinyobjloader-dev nlohmann-json3-dev libcli11-dev libopenexr-dev
      libstb-dev libtinygltf-dev libgtest-dev googletest libbenchmark-dev libsleef-dev
      clang libclang-rt-14-dev  # clang + its runtimes: the libFuzzer targets in fuzz/
      chromium)                 # headless Chromium: the viewer's screenshot test
# node and npm: Debian's packages unless some node is already installed (the viewer and its tests).
command -v node >/dev/null || PKGS+=(nodejs)
command -v npm >/dev/null || PKGS+=(npm)
missing=()
for p in "${PKGS[@]}"; do
  dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
done
if ((${#missing[@]})); then
  SUDO=""; [ "$(id -u)" -eq 0 ] || SUDO="sudo"
  echo "setup: installing ${missing[*]}" >&2
  $SUDO apt-get update -qq
  DEBIAN_FRONTEND=noninteractive $SUDO apt-get install -y -qq "${missing[@]}" >/dev/null
fi
# The viewer's npm packages (three, esbuild, gltf-validator, playwright-core) exactly as locked;
# again only when the lock file changed since the last install.
viewer="$(dirname "$0")/../viewer"
if ! cmp -s "$viewer/package-lock.json" "$viewer/node_modules/.penumbra-installed-lock"; then
  echo "setup: npm ci in viewer/" >&2
  (cd "$viewer" && npm ci --no-audit --no-fund --loglevel=error >/dev/null)
  cp "$viewer/package-lock.json" "$viewer/node_modules/.penumbra-installed-lock"
fi
echo "setup: all dependencies present" >&2
