#!/usr/bin/env bash
# The Khronos glTF Validator (npm gltf-validator) on glTF / GLB files: a summary per file; exits 1
# when any file has an error. Installs the validator with npm into NPM_DIR (default build/npm,
# kept between runs; one install at a time, under a lock, so parallel tests can call this).
# usage: scripts/validate-gltf.sh [--npm-dir NPM_DIR] FILE.glb|FILE.gltf...
#        scripts/validate-gltf.sh [--npm-dir NPM_DIR] --install
# Exits 77 (a skip) when node/npm are missing or the install fails (offline; not retried for an
# hour); under CI=true that is a failure (scripts/skip.sh).
set -euo pipefail
here="$(cd "$(dirname "$0")/.." && pwd)"
source "$here/scripts/skip.sh"
npm_dir="$here/build/npm"
if [ "${1:-}" = "--npm-dir" ]; then npm_dir="$2"; shift 2; fi
install_only=0
if [ "${1:-}" = "--install" ]; then install_only=1; shift; fi
if [ "$install_only" = 0 ] && [ $# -eq 0 ]; then
  echo "usage: scripts/validate-gltf.sh [--npm-dir NPM_DIR] FILE.glb|FILE.gltf... | --install"; exit 2
fi
if ! command -v node >/dev/null || ! command -v npm >/dev/null; then
  skip "node and npm are needed for the glTF validator (apt-get install nodejs npm)"
fi
if [ ! -f "$npm_dir/node_modules/gltf-validator/package.json" ]; then
  mkdir -p "$npm_dir"
  exec 9>"$npm_dir/install.lock"
  flock 9
  if [ ! -f "$npm_dir/node_modules/gltf-validator/package.json" ]; then
    if [ -f "$npm_dir/install.failed" ] && [ -z "$(find "$npm_dir/install.failed" -mmin +60)" ]; then
      skip "npm install gltf-validator failed less than an hour ago (offline?), see $npm_dir/install.log"
    fi
    if ! npm install --prefix "$npm_dir" --no-save --no-audit --no-fund gltf-validator@2.0.0-dev.3.10 >"$npm_dir/install.log" 2>&1; then
      touch "$npm_dir/install.failed"
      skip "npm install gltf-validator failed (offline?), see $npm_dir/install.log"
    fi
    rm -f "$npm_dir/install.failed"
  fi
  exec 9>&-
fi
[ "$install_only" = 1 ] && exit 0
NODE_PATH="$npm_dir/node_modules" node "$here/tests/gltf_validate.cjs" "$@"
