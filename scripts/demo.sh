#!/usr/bin/env bash
# Installs what is missing, builds, and runs the main job: the quick-start sample (bake a small
# asset, load it in place, breathe it, print what it did), then `pneuma-bake demo` (the default
# learned model, committed in baker/data and copied into build/share by the target
# pneuma_default_model -> bake onto two bodies -> clip -> GLB, heat maps, plots,
# out/demo/index.html, and the breath studio in out/demo/studio/ with the WebAssembly build).
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/install-deps.sh
cmake -S . -B build -G Ninja -DCMAKE_BUILD_TYPE=Release >/dev/null
cmake --build build -j"${JOBS:-2}" --target pneuma_quickstart pneuma-bake pneuma_default_model
# The breath studio's page and WebAssembly modules: a target only when the build found emscripten.
if ! log=$(cmake --build build -j"${JOBS:-2}" --target pneuma_studio_page 2>&1); then
  echo "$log" | tail -5
  echo "demo: the breath studio is not built (PNEUMA_BUILD_WASM needs emscripten): the demo writes none"
fi
mkdir -p out
build/samples/pneuma_quickstart out
# The header as JSON, kept in a file: piping into `head` would end `info` with SIGPIPE (status 141)
# under pipefail once head has its lines.
build/baker/pneuma-bake info out/quickstart.pnb > out/quickstart.info.json
sed -n '1,40p' out/quickstart.info.json
build/baker/pneuma-bake demo --out out/demo
