#!/usr/bin/env bash
# The demo page's 3D view without a browser, on the output of `pneuma-bake demo`: installs
# three.js and the Khronos glTF Validator with npm into NPM_DIR (default build/npm-three, kept
# between runs), and checks with tests/demo_glb_check.mjs that three.js loads both GLBs and that
# their animation changes the morph weights over time, and that the validator reports 0 errors.
# (The page in a real browser: scripts/check-browser.sh.)
# usage: scripts/check-demo.sh DEMO_DIR [NPM_DIR]
# Exits 77 (CTest SKIP) when node/npm are missing or the install fails (offline); under CI=true
# that is a failure (scripts/skip.sh, scripts/npm-packages.sh).
set -euo pipefail
here="$(cd "$(dirname "$0")/.." && pwd)"
source "$here/scripts/skip.sh"
source "$here/scripts/npm-packages.sh"
demo="${1:?usage: scripts/check-demo.sh DEMO_DIR [NPM_DIR]}"
npm_dir="${2:-$here/build/npm-three}"
for f in default_breathing.glb second_breathing.glb; do
  [ -f "$demo/$f" ] || { echo "check-demo: $demo/$f not found (run pneuma-bake demo --out $demo first)"; exit 1; }
done
npm_packages "$npm_dir" three@0.160 gltf-validator@2.0.0-dev.3.10
# ES modules resolve 'three' from node_modules beside the script.
cp "$here/tests/demo_glb_check.mjs" "$npm_dir/"
node "$npm_dir/demo_glb_check.mjs" "$demo/default_breathing.glb" "$demo/second_breathing.glb"
NODE_PATH="$npm_dir/node_modules" node "$here/tests/gltf_validate.cjs" "$demo/default_breathing.glb" "$demo/second_breathing.glb"
