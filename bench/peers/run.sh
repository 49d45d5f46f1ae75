#!/usr/bin/env bash
# Peer comparison of armplan against scipy (Delaunay, all-pairs shortest paths) and OMPL
# (RRT-Connect, PRM) on identical inputs, in one run. See bench/peers/RESULTS.md.
#
#   bench/peers/run.sh           full run (about 15 minutes on 2 cores): updates
#                                bench/peers/RESULTS.md's tables and bench/peers/peers.png
#   bench/peers/run.sh --quick   smoke run (about 2 minutes after the build): results only
#                                in the results directory, nothing in the tree changes
#
# Needs cargo and python3 (3.11: PyPI's ompl 2.0.1 wheel is cp311) with venv; the Python
# packages are installed into target/peers-venv. Raw results go to
# bench/peers/results/{full,quick}/ (git-ignored), or to $PEERS_RESULTS.
set -euo pipefail

mode=full
case "${1:-}" in
  --quick) mode=quick ;;
  "") ;;
  *) echo "usage: $0 [--quick]" >&2; exit 2 ;;
esac

root="$(cd "$(dirname "${BASH_SOURCE[0]}")/../.." && pwd)"
cd "$root"
results="${PEERS_RESULTS:-$root/bench/peers/results/$mode}"
venv="$root/target/peers-venv"

echo "== build (release)" >&2
cargo build --release --quiet -p armplan-bench-tools --bin export_peer_inputs
exe="$root/target/release/export_peer_inputs"

echo "== python environment ($venv)" >&2
if [ ! -x "$venv/bin/python" ]; then
  python3 -m venv "$venv"
fi
"$venv/bin/python" -m pip install --quiet --disable-pip-version-check \
  numpy==2.4.6 scipy==1.17.1 matplotlib==3.11.2 ompl==2.0.1

if [ "$mode" = quick ]; then
  export_args=(--delaunay-sizes 2000,20000 --apsp-sizes 1000,2000 --queries 10 --runs 2
               --time-limit 0.5 --model-checks 2000)
  compare_args=(--rounds 2 --time-limit 0.5 --prm-grow 2 --chunk 5)
else
  export_args=(--delaunay-sizes 2000,20000,100000 --apsp-sizes 1000,2000,4000 --queries 100
               --runs 5 --time-limit 1.0 --model-checks 10000)
  compare_args=(--rounds 5 --time-limit 1.0 --prm-grow 10 --chunk 10 --publish)
fi

echo "== export inputs and our results ($results)" >&2
if [ -e "$results" ] && [ -n "$(ls -A "$results")" ] && [ ! -e "$results/meta.json" ]; then
  echo "$results is not empty and holds no earlier results: refusing to clear it" >&2
  exit 1
fi
rm -rf "$results"
mkdir -p "$results"
"$exe" export --out "$results" --samples 2000 --seed 1 --query-seed 7 "${export_args[@]}"

echo "== compare" >&2
cd "$root/bench/peers"
"$venv/bin/python" compare.py --results "$results" --exe "$exe" \
  --command "bench/peers/run.sh${1:+ $1}" "${compare_args[@]}"
