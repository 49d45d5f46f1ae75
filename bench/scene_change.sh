#!/usr/bin/env bash
# Scene changes over HTTP (issue 17): starts a release server on its defaults (loopback,
# free port, temporary data directory), runs bench/scene_change.py against it, stops it.
#
#   bash bench/scene_change.sh [--changes N] [--pause-ms MS] [--seed S] [--patch]
#
# Builds target/release/armplan first (a no-op when it is up to date). Prints the script's JSON line.
set -euo pipefail
cd "$(dirname "$0")/.."
cargo build --release --locked --bin armplan
source scripts/lib.sh
LOG=$(mktemp)
armplan_start "$LOG" --
python3 bench/scene_change.py --url "$ARMPLAN_URL" "$@"
armplan_stop
armplan_log_clean "$LOG"
rm -f "$LOG"
