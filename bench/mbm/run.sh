#!/usr/bin/env bash
# MotionBenchMaker-style benchmark of armplan and OMPL on the spherized Panda and UR5.
# See bench/mbm/README.md.
#
#   bench/mbm/run.sh           full: 10 problems per family, Panda and UR5 (140 problems)
#   bench/mbm/run.sh --quick   smoke: 2 problems per family, Panda only (14 problems)
#
# Needs python3.11 with venv (PyPI's ompl 2.0.1 wheel is cp311); numpy and ompl go into
# target/mbm-venv. The armplan side uses target/release/armplan (or $ARMPLAN_BIN); it is
# skipped, with a message, when that binary is missing or has no "panda"/"ur5" preset.
# Results (problems, raw JSON, RESULTS.md) go to bench/mbm/results/<mode>/ (git-ignored),
# or to $MBM_RESULTS.
set -euo pipefail

mode=full
case "${1:-}" in
  --quick) mode=quick ;;
  "") ;;
  *) echo "usage: $0 [--quick]" >&2; exit 2 ;;
esac

root="$(cd "$(dirname "${BASH_SOURCE[0]}")/../.." && pwd)"
here="$root/bench/mbm"
results="${MBM_RESULTS:-$here/results/$mode}"
venv="$root/target/mbm-venv"
exe="${ARMPLAN_BIN:-$root/target/release/armplan}"
py=python3.11
command -v "$py" >/dev/null || py=python3

echo "== python environment ($venv)" >&2
if [ ! -x "$venv/bin/python" ]; then
  "$py" -m venv "$venv"
fi
"$venv/bin/python" -m pip install --quiet --disable-pip-version-check numpy==2.4.6 ompl==2.0.1
cd "$here"
"$venv/bin/python" robot.py --selftest >&2

if [ "$mode" = quick ]; then
  robots=(panda); count=2
else
  robots=(panda ur5); count=10
fi

echo "== problems ($results/problems)" >&2
rm -rf "$results"
mkdir -p "$results/problems"
for robot in "${robots[@]}"; do
  "$venv/bin/python" generate.py --robot "$robot" --family all --count "$count" --seed 1 \
    --out "$results/problems"
done

echo "== OMPL (RRTConnect, 1 s, simplifySolution)" >&2
"$venv/bin/python" run_ompl.py --problems "$results/problems" --out "$results/ompl.json" \
  --time-limit 1.0 --seed 1

echo "== armplan ($exe)" >&2
armplan_json=()
if [ ! -x "$exe" ]; then
  echo "armplan run skipped: no binary at $exe (cargo build --release --bin armplan)" >&2
else
  rc=0
  "$venv/bin/python" run_armplan.py --problems "$results/problems" --out "$results/armplan.json" \
    --exe "$exe" || rc=$?
  if [ "$rc" = 3 ]; then
    echo "armplan run skipped: this binary has no panda/ur5 preset (see $results/armplan.json)" >&2
  elif [ "$rc" != 0 ]; then
    echo "armplan run failed (status $rc)" >&2
    exit "$rc"
  fi
  armplan_json=(--armplan "$results/armplan.json")
fi

echo "== report ($results/RESULTS.md)" >&2
"$venv/bin/python" report.py --ompl "$results/ompl.json" "${armplan_json[@]}" \
  --problems "$results/problems" --out "$results/RESULTS.md" \
  --command "bench/mbm/run.sh${1:+ $1}" >/dev/null
cat "$results/RESULTS.md"
