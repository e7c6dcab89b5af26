#!/usr/bin/env bash
# Regenerates the default learned model that ships with pneuma-bake, with the project's own
# pipeline: `pneuma-bake synth` (6 subjects, 4 scans per trial, seed 1) into a scratch corpus,
# then `pneuma-bake learn` with its default settings. Writes OUT_DIR/default_model.pnml and its
# training report OUT_DIR/default_model_report/ (figures 10-12, summary, report.json).
# Same pneuma-bake binary, same bytes (docs/default-model.md). The build runs this (target
# pneuma_default_model, into build/share/pneuma); the test "default model: ..." runs it again
# and compares.
#   usage: scripts/default-model.sh PNEUMA_BAKE OUT_DIR
set -euo pipefail
bake=${1:?usage: scripts/default-model.sh PNEUMA_BAKE OUT_DIR}
out=${2:?usage: scripts/default-model.sh PNEUMA_BAKE OUT_DIR}
mkdir -p "$out"
tmp=$(mktemp -d "$out/.default-model.XXXXXX")
trap 'rm -rf "$tmp"' EXIT
echo "default model: synth (6 subjects, seed 1)" >&2
"$bake" synth --subjects 6 --scans-per-trial 4 --seed 1 --quiet --out "$tmp/corpus"
echo "default model: learn" >&2
"$bake" learn "$tmp/corpus" --out "$tmp/default_model.pnml" --report "$tmp/default_model_report" --quiet
rm -rf "$out/default_model_report"
mv "$tmp/default_model_report" "$out/default_model_report"
mv -f "$tmp/default_model.pnml" "$out/default_model.pnml"
echo "default model: wrote $out/default_model.pnml ($(stat -c %s "$out/default_model.pnml") bytes) and $out/default_model_report/" >&2
