#!/bin/sh
# `dangerfield run` against the simulated devices for SECONDS (default 405 s,
# > 10^5 cycles of 4 ms) while one busy process per core loads the machine
# (docs/benchmarks.md, "Real-time behaviour under load"). The task of
# cells/fake_cell.yaml repeats for the whole run. FIFO=0 runs the loop with
# normal scheduling instead of SCHED_FIFO 80.
# Usage: [FIFO=0] scripts/run_under_load.sh [OUT_DIR] [SECONDS]
set -eu
cd "$(dirname "$0")/.."
DF=${DANGERFIELD:-build-release/apps/dangerfield}
OUT=${1:-load_out}
SECONDS_RUN=${2:-405}
mkdir -p "$OUT"
# The cell: the task repeats; scheduling as asked; its static obstacles
# file, relative to cells/, found from the copy too.
sed -e 's/^stop_when_done: true/stop_when_done: false/' -e 's/^  cycles: 3/  cycles: 1000/' \
  -e "s|^static_obstacles: \.\./|static_obstacles: $PWD/|" \
  cells/fake_cell.yaml > "$OUT/cell.yaml"
if [ "${FIFO:-1}" = 0 ]; then
  sed -i -e 's/^  fifo_priority: .*/  fifo_priority: 0/' -e 's/^  lock_memory: .*/  lock_memory: false/' \
    "$OUT/cell.yaml"
fi
# The load: one busy process per core, at normal priority.
pids=""
for _ in $(seq "$(nproc)"); do
  yes > /dev/null &
  pids="$pids $!"
done
trap 'kill $pids 2>/dev/null || true' EXIT
. scripts/fake_devices.sh
start_fake_devices "$OUT" $((SECONDS_RUN + 15)) "" "--loop"
"$DF" run --config "$OUT/cell.yaml" --duration "$SECONDS_RUN" --log "$OUT" | tee "$OUT/run.txt"
kill $pids 2>/dev/null || true
wait 2>/dev/null || true
cat "$OUT/robot_report.json"
