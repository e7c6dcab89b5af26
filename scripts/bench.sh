#!/usr/bin/env bash
# Builds and runs the runtime benchmarks with 5 repetitions; the roofline table uses medians.
# BENCH=clip runs only the breath clip benchmarks (sampling and per-NPC update), BENCH=runtime only the kernels
# (with BreathSCAPE's per-frame solve against the runtime on the default model's bake).
# PNEUMA_BENCH_TIME=cpu makes the roofline table use CPU time instead of wall time (shared machines).
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/install-deps.sh
cmake -S . -B build -G Ninja -DCMAKE_BUILD_TYPE=Release >/dev/null
targets=(pneuma_bench pneuma_bench_clip)
# pneuma_bench's BreathSCAPE cases (bench_scape.cpp) read the default model (without it they are
# skipped with a message). The target list is read whole, not through a pipe into grep -q.
help=$(cmake --build build --target help)
if [[ "$help" == *$'\n'pneuma_default_model:* ]]; then targets+=(pneuma_default_model); fi
cmake --build build -j"${JOBS:-2}" --target "${targets[@]}"
lscpu | grep -E 'Model name|^CPU\(s\)' || true
g++ --version | sed -n 1p
args=(--benchmark_repetitions=5 --benchmark_report_aggregates_only=true --benchmark_min_time=0.2 "$@")
if [[ "${BENCH:-all}" != clip ]]; then build/bench/pneuma_bench "${args[@]}"; fi
if [[ "${BENCH:-all}" != runtime ]]; then build/bench/pneuma_bench_clip "${args[@]}"; fi
