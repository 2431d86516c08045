#!/usr/bin/env bash
# Installs penumbra's build dependencies from Debian 12 packages (idempotent; run as root).
# Only missing packages are installed; apt-get update runs once when something is missing.
set -euo pipefail
PKGS=(build-essential cmake g++ libembree-dev libtbb-dev libcgal-dev libgmp-dev libmpfr-dev
      libeigen3-dev libtinyobjloader-dev nlohmann-json3-dev libcli11-dev libopenexr-dev
      libstb-dev libtinygltf-dev libgtest-dev googletest libbenchmark-dev
      clang libclang-rt-14-dev)  # clang + its runtimes: the libFuzzer targets in fuzz/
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
echo "setup: all dependencies present" >&2
