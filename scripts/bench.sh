#!/usr/bin/env bash
# Builds and runs the runtime benchmarks with 5 repetitions; the roofline table uses medians.
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/install-deps.sh
cmake -S . -B build -G Ninja -DCMAKE_BUILD_TYPE=Release >/dev/null
cmake --build build -j"${JOBS:-2}" --target pneuma_bench
lscpu | grep -E 'Model name|^CPU\(s\)' || true
g++ --version | head -n1
build/bench/pneuma_bench --benchmark_repetitions=5 --benchmark_report_aggregates_only=true --benchmark_min_time=0.2 "$@"
