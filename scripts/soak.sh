#!/usr/bin/env bash
# A bounded soak of armplan on loopback (docs/reliability.md, "Load" and "Safety").
#
#   bash scripts/soak.sh                  # the short soak (60 s of load), as in scripts/test.sh
#   bash scripts/soak.sh --duration 1800  # the long soak (30 min)
#
# Builds the release server and the soak client (bench-tools/src/bin/soak.rs), starts the server on
# a free loopback port with a temporary store and a small cache budget, runs the client
# (plan clients on prepared scenes; builder clients posting, planning on and deleting new
# scenes; every path re-verified by the test kit's independent oracle; server RSS sampled),
# stops the server with SIGTERM (it must exit 0) and leaves the report in
# target/soak-report.json. Exits non-zero if any check fails.
#
# Options: --duration S (load time, default 60), --max-requests N (default 200000),
#          --plan-clients N (8), --build-clients N (2), --cache-mib N (64), --seed N (1).
set -euo pipefail
cd "$(dirname "$0")/.."

DURATION=60 MAX_REQUESTS=200000 PLAN_CLIENTS=8 BUILD_CLIENTS=2 CACHE_MIB=64 SEED=1
while [[ $# -gt 0 ]]; do
    case "$1" in
        --duration) DURATION=$2 ;;
        --max-requests) MAX_REQUESTS=$2 ;;
        --plan-clients) PLAN_CLIENTS=$2 ;;
        --build-clients) BUILD_CLIENTS=$2 ;;
        --cache-mib) CACHE_MIB=$2 ;;
        --seed) SEED=$2 ;;
        *) echo "unknown option $1" >&2; exit 2 ;;
    esac
    shift 2
done
CACHE_BYTES=$((CACHE_MIB << 20))

source scripts/lib.sh
cargo build --release --locked -p armplan -p armplan-bench-tools --bin armplan --bin soak

LOG=target/soak-server.log
armplan_start "$LOG" RUST_LOG=warn -- --cache-bytes "$CACHE_BYTES" --build-concurrency 1 \
    --build-queue 4 --plan-queue 64

status=0
timeout $((DURATION + 600)) target/release/soak --url "$ARMPLAN_URL" \
    --pid "$ARMPLAN_PID" --duration-s "$DURATION" --max-requests "$MAX_REQUESTS" \
    --plan-clients "$PLAN_CLIENTS" --build-clients "$BUILD_CLIENTS" \
    --cache-bytes "$CACHE_BYTES" --seed "$SEED" --report target/soak-report.json \
    >/dev/null || status=$?

armplan_stop
armplan_log_clean "$LOG"
exit "$status"
