# Shared shell functions of armplan's scripts (sourced, not run):
#
#   source "$root/scripts/lib.sh"
#   armplan_start LOG [ENV=VALUE...] -- [SERVE ARGS...]
#   ... "$ARMPLAN_URL" ... "$ARMPLAN_PID" ...
#   armplan_stop          # SIGTERM; fails (log tail on stderr) unless it exits 0
#   armplan_log_clean LOG # fails (the lines on stderr) if LOG has ERROR lines
#
# armplan_start runs target/release/armplan (build it first) on a free loopback port,
# with a temporary data directory (ARMPLAN_DATA) and JSON logs into LOG, and waits up to
# 10 s for /healthz. It sets ARMPLAN_PORT, ARMPLAN_URL, ARMPLAN_PID, ARMPLAN_DATA and an
# EXIT trap that stops the server and removes the data directory (armplan_stop clears
# it). ENV=VALUE words before `--` go into the server's environment. Needs python3 (the
# free port) and curl.

armplan_free_port() {
    python3 -c 'import socket; s = socket.socket(); s.bind(("127.0.0.1", 0)); print(s.getsockname()[1])'
}

armplan_start() {
    local log=$1
    shift
    local envs=()
    while [[ $# -gt 0 && $1 != -- ]]; do
        envs+=("$1")
        shift
    done
    [[ ${1:-} == -- ]] && shift
    ARMPLAN_PORT=$(armplan_free_port)
    ARMPLAN_URL="http://127.0.0.1:$ARMPLAN_PORT"
    ARMPLAN_DATA=$(mktemp -d)
    env ARMPLAN_LISTEN="127.0.0.1:$ARMPLAN_PORT" ARMPLAN_DATA_DIR="$ARMPLAN_DATA" \
        ARMPLAN_LOG_FORMAT=json "${envs[@]}" target/release/armplan serve "$@" >"$log" 2>&1 &
    ARMPLAN_PID=$!
    ARMPLAN_LOG=$log
    trap armplan_cleanup EXIT
    for _ in $(seq 1 100); do
        if curl -fsS "$ARMPLAN_URL/healthz" >/dev/null 2>&1; then
            return 0
        fi
        if ! kill -0 "$ARMPLAN_PID" 2>/dev/null; then
            break
        fi
        sleep 0.1
    done
    echo "armplan_start: the server did not answer /healthz; its log:" >&2
    tail -50 "$log" >&2
    return 1
}

# The EXIT trap: stop whatever still runs, remove the data directory.
armplan_cleanup() {
    if [[ -n ${ARMPLAN_PID:-} ]] && kill -0 "$ARMPLAN_PID" 2>/dev/null; then
        kill -TERM "$ARMPLAN_PID" 2>/dev/null || true
        wait "$ARMPLAN_PID" 2>/dev/null || true
    fi
    if [[ -n ${ARMPLAN_DATA:-} ]]; then
        rm -rf "$ARMPLAN_DATA"
    fi
}

armplan_stop() {
    kill -TERM "$ARMPLAN_PID"
    local status=0
    wait "$ARMPLAN_PID" || status=$?
    trap - EXIT
    rm -rf "$ARMPLAN_DATA"
    ARMPLAN_PID=""
    if [[ $status -ne 0 ]]; then
        echo "the server did not exit cleanly (status $status); its log:" >&2
        tail -50 "$ARMPLAN_LOG" >&2
        return 1
    fi
}

armplan_log_clean() {
    if grep -q '"level":"ERROR"' "$1"; then
        echo "the server logged errors ($1):" >&2
        grep '"level":"ERROR"' "$1" | head -20 >&2
        return 1
    fi
}
