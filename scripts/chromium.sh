# Debian's chromium for the page checks (check-browser.sh, check-studio.sh), sourced after
# scripts/skip.sh.
#   ensure_chromium TAG
# installs it with apt-get (as root or with sudo) when /usr/bin/chromium is missing; a skip
# (exit 77, a failure under CI=true) when that fails, with the log in /tmp/pneuma-chromium-install.log.
ensure_chromium() {
  [ -x /usr/bin/chromium ] && return 0
  local sudo=""
  [[ $(id -u) -ne 0 ]] && sudo=sudo
  echo "$1: installing Debian's chromium"
  if ! { $sudo apt-get update -qq && DEBIAN_FRONTEND=noninteractive $sudo apt-get install -y -qq --no-install-recommends chromium; } >/tmp/pneuma-chromium-install.log 2>&1; then
    skip "/usr/bin/chromium is missing and apt-get install chromium failed, see /tmp/pneuma-chromium-install.log"
  fi
}
