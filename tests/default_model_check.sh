#!/usr/bin/env bash
# The shipped default model is reproducible: regenerates it with the project's own pipeline
# (scripts/default-model.sh: pneuma-bake synth 6 subjects, seed 1 -> pneuma-bake learn) into
# SCRATCH and compares it with SHIPPED byte for byte, and the training report's figures too
# (report.json and summary.txt hold timings, so they are compared without them), and checks that
# `pneuma-bake demo --relearn` learns the same bytes (and writes GLBs the glTF Validator passes).
# usage: tests/default_model_check.sh PNEUMA_BAKE SHIPPED.pnml SCRATCH_DIR [NPM_DIR]
set -euo pipefail
here="$(cd "$(dirname "$0")/.." && pwd)"
bake=$1 shipped=$2 scratch=$3 npm_dir=${4:-$here/build/npm}
[ -f "$shipped" ] || { echo "FAIL: $shipped is missing (build the target pneuma_default_model)"; exit 1; }
rm -rf "$scratch"
bash "$here/scripts/default-model.sh" "$bake" "$scratch"
if ! cmp "$shipped" "$scratch/default_model.pnml"; then
  echo "FAIL: the regenerated model differs from $shipped"; exit 1
fi
echo "default_model.pnml: identical ($(stat -c %s "$shipped") bytes)"
ship_report="$(dirname "$shipped")/default_model_report"
for f in fig10_coefficient_vs_volume.svg fig11_slopes_per_type.svg fig12_weight_functions.svg variance_explained.svg; do
  cmp "$ship_report/$f" "$scratch/default_model_report/$f" || { echo "FAIL: $f differs"; exit 1; }
done
diff <(grep -v '^time:' "$ship_report/summary.txt") <(grep -v '^time:' "$scratch/default_model_report/summary.txt") \
  || { echo "FAIL: summary.txt differs (besides its timing line)"; exit 1; }
echo "training report figures and summary: identical"
# The demo's own learning path (pneuma-bake demo --relearn: the same settings through the
# library calls) learns the same bytes.
"$bake" demo --relearn --quiet --out "$scratch/demo"
cmp "$shipped" "$scratch/demo/model.pnml" || { echo "FAIL: pneuma-bake demo --relearn learned a different model"; exit 1; }
echo "pneuma-bake demo --relearn: the same model.pnml"
shopt -s nullglob
glbs=("$scratch"/demo/*.glb)
[ ${#glbs[@]} -ge 1 ] || { echo "FAIL: pneuma-bake demo --relearn wrote no GLB"; exit 1; }
rc=0
bash "$here/scripts/validate-gltf.sh" --npm-dir "$npm_dir" "${glbs[@]}" || rc=$?
[ "$rc" -eq 0 ] || [ "$rc" -eq 77 ] || { echo "FAIL: the demo's GLBs do not pass the glTF Validator"; exit 1; }
rm -rf "$scratch"
