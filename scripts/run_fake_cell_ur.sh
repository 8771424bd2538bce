#!/bin/sh
# `dangerfield run` against the simulated UR5e (RTDE), force sensor and
# tracker, all on this machine (docs/drivers.md, "Universal Robots over
# RTDE"): the machine-tending task of cells/ur5e_rtde_fake_cell.yaml with the
# person of scenarios/machine_tending.yaml. The controller is up first, as a
# real one is: `run` connects to it.
# Usage: scripts/run_fake_cell_ur.sh [OUT_DIR] [SECONDS]
set -eu
cd "$(dirname "$0")/.."
DF=${DANGERFIELD:-build-release/apps/dangerfield}
OUT=${1:-cell_ur_out}
SECONDS_MAX=${2:-130}
mkdir -p "$OUT"
. scripts/fake_devices.sh
"$DF" fake-ur --q0-deg 70,-90,90,-90,-90,0 --duration "$((SECONDS_MAX + 10))" \
  --report "$OUT/robot_report.json" >"$OUT/fake_ur.log" 2>&1 &
ROBOT=$!
# The sensor with an offset of its own and a 30 N push sideways at 60-62 s.
start_fake_sensors "$OUT" "$SECONDS_MAX" "--offset 2,-1,4,0.05,0.02,0 --push 60,62,0,30,0" ""
"$DF" run --config cells/ur5e_rtde_fake_cell.yaml --duration "$SECONDS_MAX" --log "$OUT" |
  tee "$OUT/run.txt"
kill "$FT" "$PERSON" 2>/dev/null || true
sleep 0.5  # the controller's keep-alive stop, then its report
kill "$ROBOT" 2>/dev/null || true
wait 2>/dev/null || true
echo "fake controller's report: $OUT/robot_report.json"
cat "$OUT/robot_report.json"
