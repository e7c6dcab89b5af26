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
source "$here/scripts/npm-packages.sh"
npm_dir="$here/build/npm"
if [ "${1:-}" = "--npm-dir" ]; then npm_dir="$2"; shift 2; fi
install_only=0
if [ "${1:-}" = "--install" ]; then install_only=1; shift; fi
if [ "$install_only" = 0 ] && [ $# -eq 0 ]; then
  echo "usage: scripts/validate-gltf.sh [--npm-dir NPM_DIR] FILE.glb|FILE.gltf... | --install"; exit 2
fi
npm_packages "$npm_dir" gltf-validator@2.0.0-dev.3.10
[ "$install_only" = 1 ] && exit 0
NODE_PATH="$npm_dir/node_modules" node "$here/tests/gltf_validate.cjs" "$@"
