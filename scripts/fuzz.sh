#!/usr/bin/env bash
# Builds the libFuzzer harnesses with clang (every library instrumented: libFuzzer coverage,
# ASan + UBSan) and runs each for SECONDS (default 60) on a seed corpus made from the project's
# own golden and test files (tests/data, tests/fuzz/seeds), with a dictionary where one helps.
# Findings land in build-fuzz/findings (exit 1). Usage: [FUZZ_JOBS=2] scripts/fuzz.sh [SECONDS] [HARNESS...]
# (FUZZ_JOBS: harnesses run at a time; scripts/test.sh runs every harness 60 s, 2 at a time).
set -euo pipefail
cd "$(dirname "$0")/.."
SECONDS_EACH=${1:-60}
shift || true
ALL=(fuzz_pnb fuzz_pnc fuzz_pnml fuzz_clip_csv fuzz_corpus fuzz_ply fuzz_obj fuzz_gltf)
HARNESSES=("${ALL[@]}"); [ $# -eq 0 ] || HARNESSES=("$@")
bash scripts/install-deps.sh
# The baker is on (the mesh, corpus and glTF readers live there); the tool, tests, benches,
# samples, Vulkan and WebAssembly are off, and only the harnesses are built.
cmake -S . -B build-fuzz -G Ninja -DCMAKE_BUILD_TYPE=RelWithDebInfo -DCMAKE_C_COMPILER=clang -DCMAKE_CXX_COMPILER=clang++ \
  -DPNEUMA_BUILD_FUZZ=ON -DPNEUMA_BUILD_BAKER=ON -DPNEUMA_BUILD_TESTS=OFF -DPNEUMA_BUILD_BENCH=OFF \
  -DPNEUMA_BUILD_SAMPLES=OFF -DPNEUMA_BUILD_VULKAN=OFF -DPNEUMA_BUILD_WASM=OFF >/dev/null
cmake --build build-fuzz -j"${JOBS:-2}" --target "${HARNESSES[@]}"
mkdir -p build-fuzz/findings build-fuzz/logs
S=tests/fuzz/seeds
seeds() {  # harness -> seed files
  case $1 in
    fuzz_pnb) echo tests/data/*.pnb ;;
    fuzz_pnc) echo tests/data/*.pnc ;;
    fuzz_pnml) echo tests/data/*.pnml ;;
    fuzz_clip_csv) echo $S/clip_csv/* ;;
    fuzz_corpus) echo $S/corpus/* ;;
    fuzz_ply) echo $S/ply/* ;;
    fuzz_obj) echo $S/obj/* ;;
    fuzz_gltf) echo $S/gltf/* ;;
  esac
}
dict() {
  case $1 in
    fuzz_clip_csv) echo $S/csv.dict ;;
    fuzz_corpus) echo $S/json.dict ;;
    fuzz_ply) echo $S/ply.dict ;;
    fuzz_obj) echo $S/obj.dict ;;
    fuzz_gltf) echo $S/gltf.dict ;;
  esac
}
# One harness: seeds its corpus (kept between runs), runs for SECONDS_EACH, records its exit
# status. Limits: 2 GiB RSS and 2 GiB per allocation (libFuzzer's default malloc limit = rss
# limit), 10 s per input (a hang), inputs up to 1 MiB.
run_one() {
  local name=$1 d dopt=()
  mkdir -p "build-fuzz/corpus/$name"
  # Findings of an earlier run are kept in findings/previous/ (a rerun checks the fixed code).
  mkdir -p build-fuzz/findings/previous
  find build-fuzz/findings -maxdepth 1 -type f -name "$name-*" -exec mv -f {} build-fuzz/findings/previous/ \;
  # shellcheck disable=SC2046
  cp -n $(seeds "$name") "build-fuzz/corpus/$name/" 2>/dev/null || true
  d=$(dict "$name"); [ -n "$d" ] && dopt=(-dict="$d")
  local rc=0
  "build-fuzz/tests/fuzz/$name" -max_total_time="$SECONDS_EACH" -rss_limit_mb=2048 -timeout=10 -max_len=1048576 \
    "${dopt[@]}" -artifact_prefix="build-fuzz/findings/$name-" -print_final_stats=1 "build-fuzz/corpus/$name" \
    >"build-fuzz/logs/$name.log" 2>&1 || rc=$?
  echo "$rc" >"build-fuzz/logs/$name.rc"
}
# FUZZ_JOBS harnesses at a time (default 1; CI uses 2, one per core).
JOBS_AT_ONCE=${FUZZ_JOBS:-1}
t0=$(date +%s)
running=0
for name in "${HARNESSES[@]}"; do
  if ((running >= JOBS_AT_ONCE)); then wait -n || true; running=$((running - 1)); fi
  echo "== $name for ${SECONDS_EACH}s"
  run_one "$name" &
  running=$((running + 1))
done
wait || true
failed=0
for name in "${HARNESSES[@]}"; do
  echo "== $name: exit $(cat "build-fuzz/logs/$name.rc"), corpus_inputs: $(ls "build-fuzz/corpus/$name" | wc -l)"
  grep -E "stat::number_of_executed_units|stat::peak_rss_mb|ERROR|SUMMARY|Done" "build-fuzz/logs/$name.log" || true
  if [ "$(cat "build-fuzz/logs/$name.rc")" != 0 ]; then
    failed=1
    # The report with its stack, so a CI log alone says where the bug is.
    echo "-- $name: the first report"
    grep -m1 -A40 -E "ERROR: |runtime error:|deadly signal" "build-fuzz/logs/$name.log" | grep -E "ERROR|runtime error|deadly|^ *#[0-9]+ |SUMMARY|READ|WRITE" | head -40 || true
    for f in build-fuzz/findings/"$name"-*; do
      [ -f "$f" ] && echo "-- $name: finding $(basename "$f"), $(wc -c <"$f") bytes, base64: $(head -c 4096 "$f" | base64 -w0)"
    done
  fi
done
echo "fuzz: ${#HARNESSES[@]} harnesses x ${SECONDS_EACH}s, $JOBS_AT_ONCE at a time: $(($(date +%s) - t0)) s"
if find build-fuzz/findings -maxdepth 1 -type f | grep -q .; then echo "fuzz: findings in build-fuzz/findings"; exit 1; fi
if ((failed)); then echo "fuzz: a harness failed (logs in build-fuzz/logs)"; exit 1; fi
echo "fuzz: no findings"
