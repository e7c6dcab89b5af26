#!/usr/bin/env bash
# The demo page in a real browser (tests/demo_browser_check.mjs): Debian's chromium, driven by
# playwright-core from npm. Installs what is missing: chromium with apt-get (as root or with
# sudo; scripts/install-deps.sh installs it too) and three + playwright-core with npm into NPM_DIR
# (default build/npm-browser, kept between runs). Serves DEMO_DIR (the output of `pneuma-bake
# demo`) over HTTP, opens index.html, checks the 3D view, its animation, the images and plots,
# and writes a screenshot of the page to SCREENSHOT (default DEMO_DIR/../demo_page.png) and of
# the 3D view beside it (_view.png).
# usage: scripts/check-browser.sh DEMO_DIR [NPM_DIR] [SCREENSHOT.png]
# Exits 77 (CTest SKIP) when chromium, node or npm are missing and cannot be installed (offline);
# under CI=true that is a failure (scripts/skip.sh).
set -euo pipefail
here="$(cd "$(dirname "$0")/.." && pwd)"
source "$here/scripts/skip.sh"
source "$here/scripts/chromium.sh"
source "$here/scripts/npm-packages.sh"
demo="${1:?usage: scripts/check-browser.sh DEMO_DIR [NPM_DIR] [SCREENSHOT.png]}"
npm_dir="${2:-$here/build/npm-browser}"
demo_abs="$(cd "$demo" && pwd)"
shot="${3:-$(dirname "$demo_abs")/demo_page.png}"
[ -f "$demo/index.html" ] || { echo "check-browser: $demo/index.html not found (run pneuma-bake demo --out $demo first)"; exit 1; }
ensure_chromium check-browser
npm_packages "$npm_dir" three@0.160 playwright-core@1.57
# ES modules resolve 'playwright-core' from node_modules beside the script.
cp "$here/tests/demo_browser_check.mjs" "$npm_dir/"
exec node "$npm_dir/demo_browser_check.mjs" "$demo" "$npm_dir" "$shot"
