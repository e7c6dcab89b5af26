#!/usr/bin/env bash
# The committed default model is reproducible: regenerates it with the project's own pipeline
# (scripts/default-model.sh: pneuma-bake synth 58 subjects, 15 scans per trial, seed 1 -> learn
# -> compact) into SCRATCH and compares it with COMMITTED_DIR/default_model.pnml byte for byte,
# and the training report too (report.json without its timings, summary.txt without its timing
# line, the figures and compact.txt byte for byte). Then checks that `pneuma-bake demo`'s own
# learning path (the same settings through the library calls) learns the same bytes as the
# commands, on a 4-subject corpus (the subject count is the only setting changed), and writes
# GLBs the glTF Validator passes. Keeps the learned float32 model in SCRATCH/float.pnml for the
# compression check (the next test). About 2 minutes on 2 idle cores (3.3 GB of memory).
# usage: tests/default_model_check.sh PNEUMA_BAKE COMMITTED_DIR SCRATCH_DIR [NPM_DIR]
set -euo pipefail
here="$(cd "$(dirname "$0")/.." && pwd)"
bake=$1 committed=$2 scratch=$3 npm_dir=${4:-$here/build/npm}
shipped="$committed/default_model.pnml"
[ -f "$shipped" ] || { echo "FAIL: $shipped is missing"; exit 1; }
rm -rf "$scratch"
mkdir -p "$scratch"
bash "$here/scripts/default-model.sh" "$bake" "$scratch/regen" "$scratch/float.pnml"
if ! cmp "$shipped" "$scratch/regen/default_model.pnml"; then
  echo "FAIL: the regenerated model differs from $shipped: if synth or learn changed on purpose, regenerate it with"
  echo "  bash scripts/default-model.sh $bake $committed"
  exit 1
fi
echo "default_model.pnml: identical ($(stat -c %s "$shipped") bytes)"
ship_report="$committed/default_model_report" new_report="$scratch/regen/default_model_report"
for f in fig10_coefficient_vs_volume.svg fig11_slopes_per_type.svg fig12_weight_functions.svg variance_explained.svg compact.txt; do
  cmp "$ship_report/$f" "$new_report/$f" || { echo "FAIL: $f differs"; exit 1; }
done
diff <(grep -v '^time:' "$ship_report/summary.txt") <(grep -v '^time:' "$new_report/summary.txt") \
  || { echo "FAIL: summary.txt differs (besides its timing line)"; exit 1; }
python3 - "$ship_report/report.json" "$new_report/report.json" <<'EOF' || { echo "FAIL: report.json differs (besides timing_s)"; exit 1; }
import json, sys
a, b = (json.load(open(p)) for p in sys.argv[1:3])
for j in (a, b):
    j.pop("timing_s", None)
sys.exit(0 if a == b else 1)
EOF
echo "training report (figures, compact.txt, summary, report.json): identical"
# The demo's own learning path: synth -> learn -> compact through the library calls.
"$bake" synth --subjects 4 --scans-per-trial 15 --seed 1 --quiet --out "$scratch/small_corpus"
"$bake" learn "$scratch/small_corpus" --out "$scratch/small_float.pnml" --quiet
"$bake" compact "$scratch/small_float.pnml" --out "$scratch/small.pnml" --quiet
"$bake" demo --subjects 4 --seed 1 --quiet --out "$scratch/demo"
cmp "$scratch/small.pnml" "$scratch/demo/model.pnml" || { echo "FAIL: pneuma-bake demo --subjects 4 learned a different model than synth + learn + compact"; exit 1; }
echo "pneuma-bake demo --subjects 4: the same model.pnml as synth + learn + compact"
shopt -s nullglob
glbs=("$scratch"/demo/*.glb)
[ ${#glbs[@]} -ge 1 ] || { echo "FAIL: pneuma-bake demo --subjects 4 wrote no GLB"; exit 1; }
rc=0
bash "$here/scripts/validate-gltf.sh" --npm-dir "$npm_dir" "${glbs[@]}" || rc=$?
[ "$rc" -eq 0 ] || [ "$rc" -eq 77 ] || { echo "FAIL: the demo's GLBs do not pass the glTF Validator"; exit 1; }
rm -rf "$scratch/regen" "$scratch/small_corpus" "$scratch/small_float.pnml" "$scratch/small_float.pnml.report" "$scratch/small.pnml" "$scratch/demo"
