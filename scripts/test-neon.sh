#!/usr/bin/env bash
# Cross-builds the runtime and its tests for AArch64 and runs them under qemu-user: the NEON
# kernels against the scalar reference, and the whole runtime suite.
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/install-deps.sh --cross
cmake -S . -B build-aarch64 -G Ninja -DCMAKE_BUILD_TYPE=Release \
  -DCMAKE_TOOLCHAIN_FILE=cmake/aarch64-linux-gnu.cmake \
  -DPNEUMA_BUILD_BAKER=OFF -DPNEUMA_BUILD_BENCH=OFF -DPNEUMA_BUILD_SAMPLES=OFF -DPNEUMA_BUILD_WASM=OFF
cmake --build build-aarch64 -j2 --target pneuma_tests
qemu-aarch64-static -L /usr/aarch64-linux-gnu build-aarch64/tests/pneuma_tests -tc="kernel sets*" -s | grep -E "active kernels|Status"
(cd build-aarch64 && ctest -j2 --output-on-failure)
