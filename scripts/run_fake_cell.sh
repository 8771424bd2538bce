#!/bin/sh
# `dangerfield run` against the simulated robot, force sensor and tracker, all
# on this machine (README, `dangerfield run`): the task of cells/fake_cell.yaml
# (the paper's machine tending) with the person of scenarios/machine_tending.yaml.
# Usage: scripts/run_fake_cell.sh [OUT_DIR] [SECONDS]
set -eu
cd "$(dirname "$0")/.."
DF=${DANGERFIELD:-build-release/apps/dangerfield}
OUT=${1:-cell_out}
SECONDS_MAX=${2:-130}
mkdir -p "$OUT"
# The sensor (an offset of its own, a 30 N push sideways at 60-62 s) and the person.
"$DF" fake-ft --duration "$SECONDS_MAX" --offset 2,-1,4,0.05,0.02,0 --push 60,62,0,30,0 \
  >"$OUT/fake_ft.json" 2>"$OUT/fake_ft.log" &
FT=$!
"$DF" fake-person scenarios/machine_tending.yaml --duration "$SECONDS_MAX" \
  >"$OUT/fake_person.json" 2>"$OUT/fake_person.log" &
PERSON=$!
sleep 3  # the person is simulated once before it streams
# The robot, a moment after the loop is listening.
(sleep 0.5 && "$DF" fake-robot --q0-deg 70,20,-10,0,70,0 --duration "$SECONDS_MAX" \
  --report "$OUT/robot_report.json" >"$OUT/fake_robot.log" 2>&1) &
ROBOT=$!
"$DF" run --config cells/fake_cell.yaml --duration "$SECONDS_MAX" --log "$OUT" | tee "$OUT/run.txt"
kill "$FT" "$PERSON" "$ROBOT" 2>/dev/null || true
wait 2>/dev/null || true
echo "fake robot's report: $OUT/robot_report.json"
cat "$OUT/robot_report.json"
