#!/usr/bin/env bash
# The viewer's end-to-end test in headless Chromium.
#
#   scripts/e2e.sh [URL]
#
# With a URL (or ARMPLAN_URL), tests that running server. Without, builds and starts
# target/release/armplan with scripts/lib.sh (free loopback port, temporary data
# directory), tests it, fails on ERROR lines in its log and stops it. Installs what is missing: Debian's chromium and
# chromium-driver (only when /usr/bin/chromium is absent) and web/node_modules (npm ci).
# Checks that the committed web/dist is what web/src builds to (rebuilds it; fails on a
# difference). Runs the page's unit tests (node --test web/test/) first. The screenshot goes to
# docs/viewer.png (SCREENSHOT overrides).
set -euo pipefail

root=$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)
cd "$root"
url=${1:-${ARMPLAN_URL:-}}

sudo=""
if [ "$(id -u)" -ne 0 ]; then sudo=sudo; fi
if [ ! -x /usr/bin/chromium ]; then
  echo "e2e: installing chromium" >&2
  $sudo apt-get update -qq
  DEBIAN_FRONTEND=noninteractive $sudo apt-get install -y -qq chromium chromium-driver >/dev/null
fi
if [ ! -f web/node_modules/playwright-core/package.json ]; then
  echo "e2e: npm ci in web/" >&2
  (cd web && npm ci --no-audit --no-fund --loglevel=error)
fi

# The binary embeds the committed web/dist, which the e2e test below drives; the unit
# tests read web/src. Rebuild web/dist from web/src (vite, the locked versions) and fail
# if it differs from what is committed, so the page tested is the page built from the
# sources tested. Skipped with ARMPLAN_E2E_NO_DIST_CHECK=1 (a dev server, say).
if [ "${ARMPLAN_E2E_NO_DIST_CHECK:-}" != 1 ] && git -C "$root" rev-parse --git-dir >/dev/null 2>&1; then
  echo "e2e: rebuilding web/dist to compare with the committed one" >&2
  (cd web && npm run build --silent >/dev/null)
  changed=$(git -C "$root" status --porcelain --untracked-files=all -- web/dist)
  if [ -n "$changed" ]; then
    echo "e2e: web/dist is not what web/src builds to; run (cd web && npm ci && npm run build) and commit web/dist:" >&2
    echo "$changed" >&2
    exit 1
  fi
fi

log=""
if [ -z "$url" ]; then
  cargo build --release --bin armplan  # a no-op when up to date; embeds the current web/dist
  source scripts/lib.sh
  log=$(mktemp)
  armplan_start "$log"
  url=$ARMPLAN_URL
  echo "e2e: server on $url (pid $ARMPLAN_PID)" >&2
fi

# The page's pure modules first (FK against the FK example, the animation timeline).
node --test web/test/

status=0
node web/e2e/viewer.e2e.mjs "$url" || status=$?
if [ -n "$log" ]; then
  if [ "$status" -ne 0 ]; then
    echo "e2e: server log (last 40 lines):" >&2
    tail -n 40 "$log" >&2 || true
  fi
  armplan_log_clean "$log" || status=1
  armplan_stop || status=1
  rm -f "$log"
fi
exit "$status"
