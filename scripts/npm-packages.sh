# npm packages for the check scripts (validate-gltf.sh, check-demo.sh, check-gltf-animation.sh,
# check-browser.sh, check-studio.sh), sourced after scripts/skip.sh.
#   npm_packages NPM_DIR PACKAGE@VERSION...
# installs the packages into NPM_DIR (kept between runs) unless each is there already: one
# install at a time, under a lock, so parallel tests can call it. A skip (scripts/skip.sh: exit
# 77, a failure under CI=true) when node or npm is missing or the install fails (offline; not
# retried for an hour); the install's output is NPM_DIR/install.log.
npm_packages() {
  local dir="$1" p missing=0
  shift
  if ! command -v node >/dev/null || ! command -v npm >/dev/null; then
    skip "node and npm are needed (apt-get install nodejs npm)"
  fi
  for p in "$@"; do [ -f "$dir/node_modules/${p%@*}/package.json" ] || missing=1; done
  [ "$missing" = 0 ] && return 0
  mkdir -p "$dir"
  exec 9>"$dir/install.lock"
  flock 9
  missing=0
  for p in "$@"; do [ -f "$dir/node_modules/${p%@*}/package.json" ] || missing=1; done
  if [ "$missing" = 1 ]; then
    if [ -f "$dir/install.failed" ] && [ -z "$(find "$dir/install.failed" -mmin +60)" ]; then
      skip "npm install $* failed less than an hour ago (offline?), see $dir/install.log"
    fi
    if ! npm install --prefix "$dir" --no-save --no-audit --no-fund "$@" >"$dir/install.log" 2>&1; then
      touch "$dir/install.failed"
      skip "npm install $* failed (offline?), see $dir/install.log"
    fi
    rm -f "$dir/install.failed"
  fi
  exec 9>&-
}
