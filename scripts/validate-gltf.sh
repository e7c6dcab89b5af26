#!/usr/bin/env bash
# Khronos glTF Validator check of the baker's glTF output (issue 5: 0 errors).
# usage: scripts/validate-gltf.sh TOOL_TESTS_BINARY [NPM_DIR]
# Runs the glTF output test case of the tool tests with PNEUMA_GLTF_OUT set, installs
# gltf-validator with npm into NPM_DIR (default: build/npm, kept between runs), validates every
# .glb/.gltf written. Exits 77 (CTest SKIP) when node/npm are missing or the install fails.
set -euo pipefail
here="$(cd "$(dirname "$0")/.." && pwd)"
tests_bin="$1"
npm_dir="${2:-$here/build/npm}"
if ! command -v node >/dev/null || ! command -v npm >/dev/null; then
  echo "skipped: node and npm are needed for the glTF validator (apt-get install nodejs npm)"; exit 77
fi
if [ ! -f "$npm_dir/node_modules/gltf-validator/package.json" ]; then
  mkdir -p "$npm_dir"
  if ! npm install --prefix "$npm_dir" --no-save --no-audit --no-fund gltf-validator@2.0.0-dev.3.10 >"$npm_dir/install.log" 2>&1; then
    echo "skipped: npm install gltf-validator failed (offline?), see $npm_dir/install.log"; exit 77
  fi
fi
out="$(mktemp -d)"
trap 'rm -rf "$out"' EXIT
PNEUMA_GLTF_OUT="$out" "$tests_bin" -tc="bake: glTF*" >"$out/test.log" 2>&1 || { cat "$out/test.log"; exit 1; }
files=("$out"/*.glb "$out"/*.gltf)
echo "validating ${#files[@]} files"
NODE_PATH="$npm_dir/node_modules" node "$here/tests/gltf_validate.cjs" "${files[@]}"
