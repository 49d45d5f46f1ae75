#!/usr/bin/env bash
# The viewer's end-to-end test in headless Chromium.
#
#   scripts/e2e.sh [URL]
#
# With a URL (or ARMPLAN_URL), tests that running server. Without, starts
# target/release/armplan (built if missing) on a free loopback port with a temporary data
# directory, tests it and stops it. Installs what is missing: Debian's chromium and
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

server_pid=""
data_dir=""
cleanup() {
  if [ -n "$server_pid" ]; then
    kill "$server_pid" 2>/dev/null || true
    wait "$server_pid" 2>/dev/null || true
  fi
  if [ -n "$data_dir" ]; then rm -rf "$data_dir"; fi
}
trap cleanup EXIT

if [ -z "$url" ]; then
  bin="$root/target/release/armplan"
  cargo build --release --bin armplan  # a no-op when up to date; embeds the current web/dist
  port=$(node -e 'const s=require("net").createServer().listen(0,"127.0.0.1",()=>{console.log(s.address().port);s.close()})')
  data_dir=$(mktemp -d)
  "$bin" serve --listen "127.0.0.1:$port" --data-dir "$data_dir/data" >"$data_dir/server.log" 2>&1 &
  server_pid=$!
  for _ in $(seq 1 100); do
    if "$bin" healthcheck --listen "127.0.0.1:$port" --timeout-ms 500 >/dev/null 2>&1; then break; fi
    if ! kill -0 "$server_pid" 2>/dev/null; then
      echo "e2e: the server exited" >&2
      cat "$data_dir/server.log" >&2
      exit 1
    fi
    sleep 0.2
  done
  url="http://127.0.0.1:$port"
  echo "e2e: server on $url (pid $server_pid)" >&2
fi

# The page's pure modules first (FK against the FK example, the animation timeline).
node --test web/test/

status=0
node web/e2e/viewer.e2e.mjs "$url" || status=$?
if [ "$status" -ne 0 ] && [ -n "$data_dir" ]; then
  echo "e2e: server log (last 40 lines):" >&2
  tail -n 40 "$data_dir/server.log" >&2 || true
fi
exit "$status"
