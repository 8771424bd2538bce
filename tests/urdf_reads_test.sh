#!/bin/bash
# One `dangerfield sim` reads its robot's URDF once (the scenario's reader
# loads the model; the run, the baseline and the outputs share it): the
# file opens counted with strace. Usage: urdf_reads_test.sh DANGERFIELD SOURCE_DIR
set -u
bin=$1 src=$2
command -v strace >/dev/null || { echo "SKIP: strace not installed (scripts/install-deps.sh)"; exit 77; }
# A container may forbid tracing (ptrace): nothing to count then.
strace -f -qq -e trace=openat -o /dev/null true 2>/dev/null ||
  { echo "SKIP: strace cannot trace here (ptrace not permitted)"; exit 77; }
# LeakSanitizer cannot run under ptrace: a sanitizer build counts its opens without it.
export ASAN_OPTIONS="${ASAN_OPTIONS:+$ASAN_OPTIONS:}detect_leaks=0"
out=$(mktemp -d)
trap 'rm -rf "$out"' EXIT
fail=0
for scenario in machine_tending shared_bench; do
  robot=$(sed -n 's/^robot: *\([a-z0-9_]*\).*/\1/p' "$src/scenarios/$scenario.yaml")
  strace -f -qq -e trace=openat -o "$out/trace" \
    "$bin" sim "$src/scenarios/$scenario.yaml" --out "$out/run" --no-figures --no-replay \
    >"$out/log" 2>&1 || { cat "$out/log"; echo "FAIL: sim $scenario"; exit 1; }
  n=$(grep -c "/$robot\.urdf\"" "$out/trace")
  echo "sim $scenario: $n open(s) of $robot.urdf"
  [ "$n" = 1 ] || fail=1
done
[ $fail = 0 ] && echo "each sim read its robot's URDF once" || { echo "FAIL: more than one read"; exit 1; }
