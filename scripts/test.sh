#!/usr/bin/env bash
# Installs what is missing, builds, and runs every test: the installed-package consumer, the
# PNEUMA_NO_SIMD build, ASan + UBSan, TSan on the threaded tests, a clang build, the AArch64
# NEON build under qemu, the benchmark's smoke run, every libFuzzer harness for 60 s, and last
# the full suite (its CTest summary closes the log).
# The WebAssembly build and its node and chromium tests run in the Release build and suite only
# (the other builds pass -DPNEUMA_BUILD_WASM=OFF: they would only repeat them).
# STAGES="fuzz asan" runs only the named stages (build consumer nosimd asan tsan clang
# defaultmodel neon bench fuzz suite; consumer, bench and suite need build, defaultmodel needs
# clang); unset runs them all.
set -euo pipefail
cd "$(dirname "$0")/.."
JOBS=${JOBS:-2}
bash scripts/install-deps.sh --cross

step() { printf '\n==== %s (at %d s) ====\n' "$*" "$SECONDS"; }
want() { [ -z "${STAGES:-}" ] || [[ " $STAGES " == *" $1 "* ]]; }

if want build; then
  step "build (Release)"
  cmake -S . -B build -G Ninja -DCMAKE_BUILD_TYPE=Release
  cmake --build build -j"$JOBS"
fi
if want consumer; then
  step "install + out-of-tree consumer (find_package(pneuma CONFIG))"
  rm -rf build/install build/consumer
  cmake --install build --prefix build/install >/dev/null
  cmake -S tests/consumer -B build/consumer -G Ninja -DCMAKE_PREFIX_PATH="$PWD/build/install" >/dev/null
  cmake --build build/consumer
  build/consumer/consumer tests/data/golden_v1.pnb
fi
if want nosimd; then
  step "PNEUMA_NO_SIMD: scalar kernels only"
  cmake -S . -B build-nosimd -G Ninja -DCMAKE_BUILD_TYPE=Release -DPNEUMA_NO_SIMD=ON \
    -DPNEUMA_BUILD_BAKER=OFF -DPNEUMA_BUILD_BENCH=OFF -DPNEUMA_BUILD_SAMPLES=OFF -DPNEUMA_BUILD_WASM=OFF >/dev/null
  cmake --build build-nosimd -j"$JOBS"
  (cd build-nosimd && ctest -j"$JOBS" --output-on-failure)
fi
if want asan; then
  step "ASan + UBSan"
  cmake -S . -B build-asan -G Ninja -DCMAKE_BUILD_TYPE=RelWithDebInfo -DPNEUMA_SANITIZE=address,undefined \
    -DPNEUMA_BUILD_BENCH=OFF -DPNEUMA_BUILD_WASM=OFF >/dev/null
  cmake --build build-asan -j"$JOBS"
  # Left to the Release and clang suites: the demo's kill test (20 demo runs killed at random,
  # about 4 minutes under ASan; it checks the atomic writes, the other kill tests run here) and
  # the learn targets on the paper-scale synth corpora ("learn:synth corpus: ...", 12 minutes of
  # ASan time on 1.5 GB shape matrices; the same learn code runs here on test_learn.cpp's corpora).
  (cd build-asan && ASAN_OPTIONS=detect_leaks=1 UBSAN_OPTIONS=print_stacktrace=1 ctest -j"$JOBS" --output-on-failure \
    -E "kill test: pneuma-bake demo|^learn:synth corpus: ")
fi
if want tsan; then
  step "TSan: the threaded runtime tests"
  cmake -S . -B build-tsan -G Ninja -DCMAKE_BUILD_TYPE=RelWithDebInfo -DPNEUMA_SANITIZE=thread \
    -DPNEUMA_BUILD_BAKER=OFF -DPNEUMA_BUILD_BENCH=OFF -DPNEUMA_BUILD_SAMPLES=OFF -DPNEUMA_BUILD_WASM=OFF >/dev/null
  cmake --build build-tsan -j"$JOBS" --target pneuma_tests
  TSAN_OPTIONS=halt_on_error=1 build-tsan/tests/pneuma_tests -tc="*threads*"
fi
if want clang; then
  step "clang build"
  cmake -S . -B build-clang -G Ninja -DCMAKE_BUILD_TYPE=Release -DCMAKE_C_COMPILER=clang -DCMAKE_CXX_COMPILER=clang++ \
    -DPNEUMA_BUILD_BENCH=OFF -DPNEUMA_BUILD_WASM=OFF >/dev/null
  cmake --build build-clang -j"$JOBS"
  # The docs' heavy commands run in the Release suite; under clang they would only repeat it. The
  # default model's tests run in the next stage.
  # The real characters' bakes (minutes) and the kill tests (atomic writes) run in the Release
  # suite; here the clang build runs the unit tests of the same bake and writer code.
  (cd build-clang && ctest -j"$JOBS" --output-on-failure \
    -E "commands in README.md and docs/\*.md run as written|^default model: |^characters:|kill test: ")
fi
if want defaultmodel; then
  # The suite stage runs the same test in the g++ build: both compilers' synth + learn + compact
  # must give the committed bytes (about 2 minutes).
  step "default model: the clang build regenerates the committed default_model.pnml byte for byte"
  (cd build-clang && ctest --output-on-failure -R "^default model: scripts/default-model.sh")
fi
if want neon; then
  step "AArch64 NEON under qemu"
  bash scripts/test-neon.sh
fi
if want bench; then
  step "benchmark smoke run (numbers: scripts/bench.sh)"
  # BM_Scape: BreathSCAPE against the runtime on the default model's bake (about 4 s, mostly the bake);
  # BM_Character: the default body and CesiumMan baked compressed and not (four bakes, about 6 s).
  # A case that stops with an error (SkipWithError: BreathSCAPE no longer reproducing the bake, a
  # missing model) fails the stage: Google Benchmark itself exits 0 then
  build/bench/pneuma_bench --benchmark_min_time=0.01 --benchmark_filter='BM_Sparse|BM_Batch/npc:8|BM_Scape|BM_Character' \
    --benchmark_color=false > build/bench_smoke.txt
  # (a kernel set this CPU lacks is a skip, not a failure).
  if grep "ERROR OCCURRED" build/bench_smoke.txt | grep -v "not supported on this CPU"; then
    echo "FAIL: a benchmark case stopped with an error"; exit 1
  fi
fi
if want fuzz; then
  step "fuzzing: every libFuzzer harness for 60 s, two at a time (clang, ASan + UBSan; docs/reliability.md)"
  FUZZ_JOBS=2 bash scripts/fuzz.sh 60
fi
if want suite; then
  step "full suite (Release)"
  (cd build && ctest -j"$JOBS" --output-on-failure)
fi
echo "scripts/test.sh: done after $SECONDS s"
