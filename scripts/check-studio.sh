#!/usr/bin/env bash
# The breath studio in a real browser (tests/studio_browser_check.mjs): Debian's chromium driven by
# playwright-core from npm, as scripts/check-browser.sh does for the demo page (same NPM_DIR).
# Serves ROOT, opens PAGE (the studio's index.html, relative to ROOT), checks the page (see the
# .mjs), and writes SHOT_DIR/studio_page.png and studio_heatmap.png.
# usage: scripts/check-studio.sh ROOT PAGE PNEUMA_BAKE [NPM_DIR] [SHOT_DIR] [RECORDING.csv]
# Exits 77 (CTest SKIP) when chromium, node or npm are missing and cannot be installed (offline);
# under CI=true that is a failure (scripts/skip.sh).
set -euo pipefail
here="$(cd "$(dirname "$0")/.." && pwd)"
source "$here/scripts/skip.sh"
source "$here/scripts/chromium.sh"
source "$here/scripts/npm-packages.sh"
root="${1:?usage: scripts/check-studio.sh ROOT PAGE PNEUMA_BAKE [NPM_DIR] [SHOT_DIR] [RECORDING.csv]}"
page="${2:?usage: scripts/check-studio.sh ROOT PAGE PNEUMA_BAKE [NPM_DIR] [SHOT_DIR] [RECORDING.csv]}"
bake="${3:?usage: scripts/check-studio.sh ROOT PAGE PNEUMA_BAKE [NPM_DIR] [SHOT_DIR] [RECORDING.csv]}"
npm_dir="${4:-$here/build/npm-browser}"
shots="${5:-$here/build/tests}"
recording="${6:-}"
[ -f "$root/$page" ] || { echo "check-studio: $root/$page not found (pneuma-bake studio ... --out DIR writes it)"; exit 1; }
ensure_chromium check-studio
npm_packages "$npm_dir" three@0.160 playwright-core@1.57
mkdir -p "$shots"
# ES modules resolve 'playwright-core' from node_modules beside the script.
cp "$here/tests/studio_browser_check.mjs" "$npm_dir/"
exec node "$npm_dir/studio_browser_check.mjs" "$root" "$page" "$npm_dir" "$bake" "$shots" $recording
