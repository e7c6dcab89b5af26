#!/usr/bin/env bash
# The demo page's 3D view, or a breath studio: installs three.js from npm into the folder
# (node_modules/three, which view.js and the studio import) and serves it over HTTP (browsers do
# not load ES modules or WebAssembly from file:// pages). DIR is the output of `pneuma-bake demo`
# (its studio is DIR/studio/index.html) or of `pneuma-bake studio`.
#   scripts/demo-view.sh [DIR] [PORT]     (defaults: pneuma-demo, 8000)
set -euo pipefail
dir=${1:-pneuma-demo}
port=${2:-8000}
[ -f "$dir/index.html" ] || { echo "demo-view: $dir/index.html not found; run pneuma-bake demo --out $dir (or pneuma-bake studio ... --out $dir) first" >&2; exit 1; }
command -v npm >/dev/null || { echo "demo-view: npm is needed (apt-get install npm)" >&2; exit 1; }
if [ ! -f "$dir/node_modules/three/build/three.module.js" ]; then
  (cd "$dir" && npm install --no-audit --no-fund --silent three@0.160 >/dev/null)
fi
echo "open http://localhost:$port/index.html"
[ -f "$dir/studio/index.html" ] && echo "the breath studio: http://localhost:$port/studio/index.html"
cd "$dir" && exec python3 -m http.server "$port" --bind 127.0.0.1
