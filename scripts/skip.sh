#!/usr/bin/env bash
# A check that cannot run here (node, npm, chromium, the glTF validator or a Vulkan device
# missing, or npm offline) is a skip: CTest's SKIP_RETURN_CODE 77. Under CI=true a skip is a
# failure instead (CI installs everything, so a skip there means something broke), with the
# reason printed.
#   source scripts/skip.sh; skip "REASON"   exits 77, or 1 under CI=true
#   bash scripts/skip.sh COMMAND [ARGS...]   runs COMMAND; its exit 77 becomes 1 under CI=true
skip() {
  if [ "${CI:-}" = "true" ]; then
    echo "FAILED: $* (CI=true, where a skip is a failure)"
    exit 1
  fi
  echo "skipped: $*"
  exit 77
}
if [ "${BASH_SOURCE[0]}" = "$0" ] && [ $# -gt 0 ]; then
  rc=0
  "$@" || rc=$?
  if [ "$rc" -eq 77 ]; then skip "$1 exited 77 (it could not run here)"; fi
  exit "$rc"
fi
