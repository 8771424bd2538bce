#!/bin/sh
# `dangerfield run` against the simulated robot, force sensor and tracker, all
# on this machine (docs/cli.md, `dangerfield run`): the task of cells/fake_cell.yaml
# (the paper's machine tending) with the person of scenarios/machine_tending.yaml.
# Usage: scripts/run_fake_cell.sh [OUT_DIR] [SECONDS]
set -eu
cd "$(dirname "$0")/.."
DF=${DANGERFIELD:-build-release/apps/dangerfield}
OUT=${1:-cell_out}
SECONDS_MAX=${2:-130}
mkdir -p "$OUT"
. scripts/fake_devices.sh
# The sensor with an offset of its own and a 30 N push sideways at 60-62 s.
start_fake_devices "$OUT" "$SECONDS_MAX" "--offset 2,-1,4,0.05,0.02,0 --push 60,62,0,30,0" ""
"$DF" run --config cells/fake_cell.yaml --duration "$SECONDS_MAX" --log "$OUT" | tee "$OUT/run.txt"
kill "$FT" "$PERSON" "$ROBOT" 2>/dev/null || true
wait 2>/dev/null || true
echo "fake robot's report: $OUT/robot_report.json"
cat "$OUT/robot_report.json"
