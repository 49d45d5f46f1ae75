#!/usr/bin/env bash
# Load test of armplan's query path against its own /healthz, in one run.
# Results and analysis: docs/performance.md.
#
#   bench/loadtest.sh           full run (about 6 minutes on 2 cores): 3 interleaved rounds
#                               of 10 s phases; updates docs/performance.md's tables and
#                               docs/performance.png
#   bench/loadtest.sh --smoke   smoke run (about 20 s of load after the build): one round
#                               of 2 s saturation phases with wrk; fails on any answer that
#                               is neither 2xx nor a 503 with Retry-After, on fewer than
#                               100 (or 90% of answers) 2xx per phase, on socket errors or
#                               timeouts, on percentiles that do not parse, or on a server
#                               that logs an ERROR or does not stop cleanly; nothing in the
#                               tree changes
#
# What it does: builds the release binary and the body generator
# (bench-tools/src/bin/loadtest_pairs.rs); starts `armplan serve` on a free loopback port with a
# temporary data directory; prepares the paper scene (api/examples/paper-scene.json, 2,000
# samples); writes >= 1,000 distinct seeded start/goal pairs, half of them hard (the
# straight joint motion collides, by our certified check_motion); then drives
#   GET /healthz, POST /v1/plan (optimize false; optimised), POST /v1/plan/batch
# at saturation (wrk, 2 threads, 32 connections, scripts/wrk-plan.lua cycling through
# the bodies) and, in the full run, at fixed rates (oha -q with latency correction:
# 2,000 req/s for /healthz and the table path, 1,000 req/s for optimised plans).
# bench/loadtest.py runs the phases and writes the tables; see its docstring.
#
# Bounds: loopback only; every phase is bounded in time (-d / -z) and, for wrk, in
# requests (MAX_REQUESTS); the server is stopped (SIGTERM) and the data directory
# removed on exit, however the script ends.
#
# Tables and plot again from a full run without rerunning it:
#   target/loadtest-venv/bin/python bench/loadtest.py --render-only target/loadtest/full/results.json
#
# Needs cargo, python3, curl. Installs what is missing: wrk (apt-get; sudo if not root),
# oha (full run only: `cargo install oha --locked` into target/tools, about 4.5 minutes
# once), matplotlib (full run only, into target/loadtest-venv). Results go to
# target/loadtest/{full,smoke}/ or $LOADTEST_RESULTS.
set -euo pipefail

mode=full
case "${1:-}" in
  --smoke) mode=smoke ;;
  "") ;;
  *) echo "usage: $0 [--smoke]" >&2; exit 2 ;;
esac

root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
cd "$root"
results="${LOADTEST_RESULTS:-$root/target/loadtest/$mode}"

echo "== build (release)" >&2
cargo build --release --locked --quiet --bin armplan
cargo build --release --locked --quiet -p armplan-bench-tools --bin loadtest_pairs
exe="$root/target/release/armplan"
pairs_exe="$root/target/release/loadtest_pairs"

echo "== load generators" >&2
if ! command -v wrk >/dev/null 2>&1; then
  sudo=""
  if [ "$(id -u)" -ne 0 ]; then sudo="sudo"; fi
  $sudo apt-get update -qq >/dev/null
  $sudo apt-get install -y -qq -o DPkg::Lock::Timeout=120 wrk >/dev/null
fi
wrk --version 2>&1 | head -1 >&2 || true
extra=()
if [ "$mode" = full ]; then
  oha="$root/target/tools/bin/oha"
  if [ ! -x "$oha" ]; then
    cargo install oha --locked --version 1.16.0 --root "$root/target/tools"
  fi
  "$oha" --version >&2
  venv="$root/target/loadtest-venv"
  if [ ! -x "$venv/bin/python" ]; then
    python3 -m venv "$venv"
  fi
  "$venv/bin/python" -m pip install --quiet --disable-pip-version-check matplotlib==3.11.2
  python="$venv/bin/python"
  extra=(--oha "$oha" --publish --rounds 3 --duration 10 --pairs 2000)
else
  python=python3
  extra=(--smoke --rounds 1 --duration 2 --connections 8 --max-requests 400000 --pairs 1000)
fi

echo "== server" >&2
mkdir -p "$results"
source scripts/lib.sh
armplan_start "$results/server.log" --
server=$ARMPLAN_PID
url=$ARMPLAN_URL

echo "== load ($mode; results in $results)" >&2
status=0
"$python" bench/loadtest.py --url "$url" --out "$results" --pairs-exe "$pairs_exe" \
  --server-pid "$server" --command "bench/loadtest.sh${1:+ $1}" "${extra[@]}" || status=$?
armplan_stop
armplan_log_clean "$results/server.log"
exit "$status"
