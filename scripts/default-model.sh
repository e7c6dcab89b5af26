#!/usr/bin/env bash
# Regenerates the default learned model that ships with pneuma-bake (committed in baker/data/),
# with the project's own pipeline: `pneuma-bake synth` at the paper's scale (58 subjects, 15 scans
# per trial, seed 1: 2,842 scans) into a scratch corpus, `pneuma-bake learn` with its default
# settings, then `pneuma-bake compact` (14-bit packed components, .pnml version 2). Writes
# OUT_DIR/default_model.pnml and its training report OUT_DIR/default_model_report/ (figures
# 10-12, summary, report.json, and compact.txt: what the packing changed). With FLOAT_MODEL, the
# learned float32 model (.pnml version 1, 17.8 MB) is kept there too.
# Same pneuma-bake binary, same bytes (docs/default-model.md). About 80 s on 2 idle cores, 3.3 GB
# of memory and 0.4 GB of scratch disk in OUT_DIR; the test "default model: ..." runs it and
# compares with the committed files.
#   usage: scripts/default-model.sh PNEUMA_BAKE OUT_DIR [FLOAT_MODEL]
#   e.g.:  scripts/default-model.sh build/baker/pneuma-bake baker/data     (after a change to synth or learn)
set -euo pipefail
bake=${1:?usage: scripts/default-model.sh PNEUMA_BAKE OUT_DIR [FLOAT_MODEL]}
out=${2:?usage: scripts/default-model.sh PNEUMA_BAKE OUT_DIR [FLOAT_MODEL]}
keep_float=${3:-}
mkdir -p "$out"
tmp=$(mktemp -d "$out/.default-model.XXXXXX")
trap 'rm -rf "$tmp"' EXIT
echo "default model: synth (58 subjects, 15 scans per trial, seed 1)" >&2
"$bake" synth --subjects 58 --scans-per-trial 15 --seed 1 --quiet --out "$tmp/corpus"
echo "default model: learn" >&2
"$bake" learn "$tmp/corpus" --out "$tmp/float.pnml" --report "$tmp/default_model_report" --quiet
rm -rf "$tmp/corpus"
echo "default model: compact" >&2
"$bake" compact "$tmp/float.pnml" --out "$tmp/default_model.pnml" > "$tmp/compact.log"
# The packing's numbers, without the line naming the scratch folder, for the report.
grep -v '^wrote ' "$tmp/compact.log" > "$tmp/default_model_report/compact.txt"
rm -rf "$out/default_model_report"
mv "$tmp/default_model_report" "$out/default_model_report"
mv -f "$tmp/default_model.pnml" "$out/default_model.pnml"
[ -z "$keep_float" ] || mv -f "$tmp/float.pnml" "$keep_float"
echo "default model: wrote $out/default_model.pnml ($(stat -c %s "$out/default_model.pnml") bytes) and $out/default_model_report/" >&2
