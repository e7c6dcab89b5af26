#!/usr/bin/env bash
# The character's own animation and the breathing played together in three.js, on glTF output of
# `pneuma-bake bake --gltf` (tests/gltf_animation_check.mjs): in FILE_separate.glb the character's
# animations and `breathing` as AnimationActions on one AnimationMixer, in FILE_merge.glb one
# action per animation; the skeleton must move and the morph weights change at once. Installs
# three.js (and the validator, as scripts/check-demo.sh, which shares NPM_DIR) with npm into
# NPM_DIR (default build/npm-three, kept between runs).
# usage: scripts/check-gltf-animation.sh [--npm-dir NPM_DIR] FILE_separate.glb|FILE_merge.glb...
# Exits 77 (a skip) when node/npm are missing or the install fails (offline); under CI=true that
# is a failure (scripts/skip.sh).
set -euo pipefail
here="$(cd "$(dirname "$0")/.." && pwd)"
source "$here/scripts/skip.sh"
source "$here/scripts/npm-packages.sh"
npm_dir="$here/build/npm-three"
if [ "${1:-}" = "--npm-dir" ]; then npm_dir="$2"; shift 2; fi
[ $# -gt 0 ] || { echo "usage: scripts/check-gltf-animation.sh [--npm-dir NPM_DIR] FILE_separate.glb|FILE_merge.glb..."; exit 2; }
npm_packages "$npm_dir" three@0.160 gltf-validator@2.0.0-dev.3.10
# ES modules resolve 'three' from node_modules beside the script.
cp "$here/tests/gltf_animation_check.mjs" "$npm_dir/"
node "$npm_dir/gltf_animation_check.mjs" "$@"
