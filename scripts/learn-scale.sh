#!/usr/bin/env bash
# Paper-scale learning (issue 4): writes a corpus of the paper's size with the test fixture
# (tests/corpus_fixture.hpp: 58 subjects x 4 trials x 12 scans = 2,784 scans of 10,002
# vertices), then times `pneuma-bake learn` on it and reports its peak memory (/usr/bin/time -v).
# Targets: under 10 minutes on the 2-core machine, under 8 GB.
#   scripts/learn-scale.sh [WORKDIR]     (default build/learn-scale; needs ~350 MB of disk)
set -euo pipefail
cd "$(dirname "$0")/.."
BUILD=${BUILD:-build}
WORK=${1:-$BUILD/learn-scale}
if [ ! -f "$BUILD/build.ninja" ] && [ ! -f "$BUILD/Makefile" ]; then
  cmake -S . -B "$BUILD" -G Ninja -DCMAKE_BUILD_TYPE=Release -DPNEUMA_BUILD_BENCH=OFF >/dev/null
fi
cmake --build "$BUILD" -j"${JOBS:-2}" --target pneuma-bake pneuma_make_corpus
rm -rf "$WORK"
mkdir -p "$WORK"
lscpu | grep -E 'Model name|^CPU\(s\)' || true
echo "== writing the corpus"
/usr/bin/time -v "$BUILD/tests/pneuma_make_corpus" "$WORK/corpus" --subjects 58 --trials 4 --scans 12 \
  --rings 100 --ring-vertices 100 2> "$WORK/make_corpus.time"
grep -E '^writing|Elapsed|Maximum resident' "$WORK/make_corpus.time"
du -sh "$WORK/corpus"
echo "== pneuma-bake learn"
/usr/bin/time -v -o "$WORK/learn.time" "$BUILD/baker/pneuma-bake" learn "$WORK/corpus" --out "$WORK/model.pnml" \
  --report "$WORK/report" > "$WORK/learn.out"
tail -n 40 "$WORK/learn.out"
grep -E 'Elapsed|Maximum resident|Percent of CPU' "$WORK/learn.time"
ls -l "$WORK/model.pnml"
