#!/usr/bin/env bash
# Builds the libFuzzer harnesses with clang and runs each for SECONDS (default 60) on a seed
# corpus made from the project's own golden and test files. Findings land in build-fuzz/findings.
set -euo pipefail
cd "$(dirname "$0")/.."
SECONDS_EACH=${1:-60}
bash scripts/install-deps.sh
cmake -S . -B build-fuzz -G Ninja -DCMAKE_BUILD_TYPE=RelWithDebInfo -DCMAKE_C_COMPILER=clang -DCMAKE_CXX_COMPILER=clang++ \
  -DPNEUMA_BUILD_FUZZ=ON -DPNEUMA_BUILD_BAKER=OFF -DPNEUMA_BUILD_TESTS=OFF -DPNEUMA_BUILD_BENCH=OFF -DPNEUMA_BUILD_SAMPLES=OFF >/dev/null
cmake --build build-fuzz -j"${JOBS:-2}"
mkdir -p build-fuzz/findings
run() {  # name seed-dir
  local name=$1 seeds=$2
  mkdir -p "build-fuzz/corpus/$name"
  cp -n "$seeds"/* "build-fuzz/corpus/$name/" 2>/dev/null || true
  echo "== $name for ${SECONDS_EACH}s"
  "build-fuzz/tests/fuzz/$name" -max_total_time="$SECONDS_EACH" -rss_limit_mb=2048 -timeout=10 \
    -artifact_prefix="build-fuzz/findings/$name-" -print_final_stats=1 "build-fuzz/corpus/$name" 2>&1 |
    grep -E "stat::number_of_executed_units|stat::peak_rss_mb|ERROR|SUMMARY|crash|Done" || true
}
mkdir -p build-fuzz/seeds/pnb && cp tests/data/*.pnb build-fuzz/seeds/pnb/
run fuzz_pnb build-fuzz/seeds/pnb
mkdir -p build-fuzz/seeds/pnc && cp tests/data/*.pnc build-fuzz/seeds/pnc/
run fuzz_pnc build-fuzz/seeds/pnc
mkdir -p build-fuzz/seeds/pnml && cp tests/data/*.pnml build-fuzz/seeds/pnml/
run fuzz_pnml build-fuzz/seeds/pnml
if ls build-fuzz/findings/* >/dev/null 2>&1; then echo "fuzz: findings in build-fuzz/findings"; exit 1; fi
echo "fuzz: no findings"
