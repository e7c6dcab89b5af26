#!/usr/bin/env bash
# What `pneuma-bake demo` wrote, checked as a user would see it (.ci/run runs this after the
# README's first command): index.html and every file it links are there and not empty, the
# assets load (pneuma-bake info), every GLB passes the Khronos glTF Validator with 0 errors,
# three.js plays both GLBs' breathing (scripts/check-demo.sh), the page opens in Debian's
# chromium with no errors (scripts/check-browser.sh), and so does the breath studio when the
# demo wrote one (scripts/check-studio.sh).
# usage: scripts/check-demo-output.sh DEMO_DIR
set -euo pipefail
here="$(cd "$(dirname "$0")/.." && pwd)"
demo="${1:?usage: scripts/check-demo-output.sh DEMO_DIR}"
bake="$here/build/baker/pneuma-bake"
[ -f "$demo/index.html" ] || { echo "FAIL: $demo/index.html is missing"; exit 1; }
for f in model.pnml default.pnb second.pnb breath.pnc default_breathing.glb second_breathing.glb; do
  [ -s "$demo/$f" ] || { echo "FAIL: $demo/$f is missing or empty"; exit 1; }
done
# Every local file the page links (src= and href=) exists.
missing=0
while IFS= read -r ref; do
  case "$ref" in http*|\#*|data:*|mailto:*|"") continue ;; esac
  ref="${ref%%\?*}"; ref="${ref%%#*}"
  [ -e "$demo/$ref" ] || { echo "FAIL: index.html links $ref, which is not in $demo"; missing=1; }
done < <(grep -oE '(src|href)="[^"]*"' "$demo/index.html" | sed -E 's/^(src|href)="(.*)"$/\2/' | sort -u)
[ "$missing" -eq 0 ] || exit 1
echo "index.html: every linked file is there"
for f in default.pnb second.pnb breath.pnc; do
  "$bake" info "$demo/$f" > /dev/null || { echo "FAIL: pneuma-bake info $demo/$f"; exit 1; }
done
echo "default.pnb, second.pnb, breath.pnc: pneuma-bake info reads them"
if grep -qi "the model is weak" "$demo/index.html"; then
  echo "FAIL: the demo page says the model is weak"; exit 1
fi
shopt -s nullglob
glbs=("$demo"/*.glb)
bash "$here/scripts/validate-gltf.sh" "${glbs[@]}"
bash "$here/scripts/check-demo.sh" "$demo"
bash "$here/scripts/check-browser.sh" "$demo" "$here/build/npm-browser"
if [ -f "$demo/studio/index.html" ]; then
  rec="$here/../shared/data/respiration/bio_eventrelated_100hz.csv"
  [ -f "$rec" ] || rec=""
  bash "$here/scripts/check-studio.sh" "$demo" studio/index.html "$bake" "$here/build/npm-browser" "$demo/.." $rec
else
  echo "FAIL: the demo wrote no breath studio ($demo/studio/index.html)"; exit 1
fi
echo "check-demo-output: $demo is complete"
