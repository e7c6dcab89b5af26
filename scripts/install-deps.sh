#!/usr/bin/env bash
# Installs, with one apt-get call, exactly the Debian 12 packages Pneuma needs that are missing.
# Usage: scripts/install-deps.sh [--cross]   (--cross adds the AArch64 cross compiler and qemu)
set -euo pipefail
pkgs=(build-essential cmake ninja-build pkg-config clang libclang-rt-14-dev
      libglm-dev libtinygltf-dev nlohmann-json3-dev libstb-dev libdraco-dev draco doctest-dev libbenchmark-dev
      libeigen3-dev libvulkan-dev glslc glslang-tools spirv-tools mesa-vulkan-drivers vulkan-tools
      vulkan-validationlayers libvulkan-volk-dev libcli11-dev python3
      chromium   # the report page's and the studio's browser tests (scripts/check-browser.sh, check-studio.sh)
      emscripten)  # the WebAssembly runtime and studio (PNEUMA_BUILD_WASM; pulls node-acorn)
if [[ "${1:-}" == "--cross" ]]; then pkgs+=(g++-aarch64-linux-gnu qemu-user-static); fi
# node + npm for the Khronos glTF Validator test (scripts/validate-gltf.sh); a node that already
# brings its own npm (e.g. NodeSource's nodejs) is kept as it is.
if ! command -v npm >/dev/null 2>&1; then pkgs+=(nodejs npm); fi
missing=()
for p in "${pkgs[@]}"; do
  dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
done
if ((${#missing[@]} == 0)); then
  echo "install-deps: all ${#pkgs[@]} packages present"
  exit 0
fi
echo "install-deps: installing ${missing[*]}"
SUDO=""
[[ $(id -u) -ne 0 ]] && SUDO=sudo
$SUDO apt-get update -qq
DEBIAN_FRONTEND=noninteractive $SUDO apt-get install -y -qq --no-install-recommends "${missing[@]}"
