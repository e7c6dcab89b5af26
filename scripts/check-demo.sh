#!/usr/bin/env bash
# The demo page's 3D view without a browser: runs `pneuma-bake demo`, installs three.js with npm
# into NPM_DIR (default build/npm-three, kept between runs), and checks with tests/demo_glb_check.mjs
# that three.js loads both GLBs and that their animation changes the morph weights over time, and
# that the Khronos glTF Validator reports 0 errors for them.
# usage: scripts/check-demo.sh PNEUMA_BAKE [NPM_DIR]
# Exits 77 (CTest SKIP) when node/npm are missing or the install fails (offline).
set -euo pipefail
here="$(cd "$(dirname "$0")/.." && pwd)"
bake="$1"
npm_dir="${2:-$here/build/npm-three}"
if ! command -v node >/dev/null || ! command -v npm >/dev/null; then
  echo "skipped: node and npm are needed (apt-get install nodejs npm)"; exit 77
fi
if [ ! -f "$npm_dir/node_modules/three/build/three.module.js" ]; then
  mkdir -p "$npm_dir"
  if ! npm install --prefix "$npm_dir" --no-save --no-audit --no-fund three@0.160 >"$npm_dir/install.log" 2>&1; then
    echo "skipped: npm install three failed (offline?), see $npm_dir/install.log"; exit 77
  fi
fi
if [ ! -f "$npm_dir/node_modules/gltf-validator/package.json" ]; then
  if ! npm install --prefix "$npm_dir" --no-save --no-audit --no-fund three@0.160 gltf-validator@2.0.0-dev.3.10 >"$npm_dir/install.log" 2>&1; then
    echo "skipped: npm install gltf-validator failed (offline?), see $npm_dir/install.log"; exit 77
  fi
fi
out="$(mktemp -d)"
trap 'rm -rf "$out"' EXIT
"$bake" demo --quiet --out "$out/demo"
# ES modules resolve 'three' from node_modules beside the script.
cp "$here/tests/demo_glb_check.mjs" "$npm_dir/"
node "$npm_dir/demo_glb_check.mjs" "$out/demo/default_breathing.glb" "$out/demo/second_breathing.glb"
NODE_PATH="$npm_dir/node_modules" node "$here/tests/gltf_validate.cjs" "$out/demo/default_breathing.glb" "$out/demo/second_breathing.glb"
