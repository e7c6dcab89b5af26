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
demo="${1:?usage: scripts/check-browser.sh DEMO_DIR [NPM_DIR] [SCREENSHOT.png]}"
npm_dir="${2:-$here/build/npm-browser}"
demo_abs="$(cd "$demo" && pwd)"
shot="${3:-$(dirname "$demo_abs")/demo_page.png}"
[ -f "$demo/index.html" ] || { echo "check-browser: $demo/index.html not found (run pneuma-bake demo --out $demo first)"; exit 1; }
if [ ! -x /usr/bin/chromium ]; then
  SUDO=""
  [[ $(id -u) -ne 0 ]] && SUDO=sudo
  echo "check-browser: installing Debian's chromium"
  if ! { $SUDO apt-get update -qq && DEBIAN_FRONTEND=noninteractive $SUDO apt-get install -y -qq --no-install-recommends chromium; } >/tmp/pneuma-chromium-install.log 2>&1; then
    skip "/usr/bin/chromium is missing and apt-get install chromium failed, see /tmp/pneuma-chromium-install.log"
  fi
fi
if ! command -v node >/dev/null || ! command -v npm >/dev/null; then
  skip "node and npm are needed (apt-get install nodejs npm)"
fi
if [ ! -f "$npm_dir/node_modules/playwright-core/package.json" ] || [ ! -f "$npm_dir/node_modules/three/build/three.module.js" ]; then
  mkdir -p "$npm_dir"
  if ! npm install --prefix "$npm_dir" --no-save --no-audit --no-fund three@0.160 playwright-core@1.57 >"$npm_dir/install.log" 2>&1; then
    skip "npm install three playwright-core failed (offline?), see $npm_dir/install.log"
  fi
fi
# ES modules resolve 'playwright-core' from node_modules beside the script.
cp "$here/tests/demo_browser_check.mjs" "$npm_dir/"
exec node "$npm_dir/demo_browser_check.mjs" "$demo" "$npm_dir" "$shot"
