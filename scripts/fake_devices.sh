# The simulated devices of a fake cell, for scripts/run_fake_cell.sh,
# scripts/run_fake_cell_ur.sh and scripts/run_under_load.sh (sourced; $DF is
# the dangerfield binary): the force sensor, the person of
# scenarios/machine_tending.yaml, and the robot a moment after the loop is
# listening, each logging into OUT.
# Usage: start_fake_sensors OUT SECONDS "FAKE_FT_OPTIONS" "FAKE_PERSON_OPTIONS"
#        start_fake_devices OUT SECONDS "FAKE_FT_OPTIONS" "FAKE_PERSON_OPTIONS"  (and the IRC5)
start_fake_sensors() {
  out=$1
  seconds=$2
  # shellcheck disable=SC2086  # the options are words
  "$DF" fake-ft --duration "$seconds" $3 >"$out/fake_ft.json" 2>"$out/fake_ft.log" &
  FT=$!
  # shellcheck disable=SC2086
  "$DF" fake-person scenarios/machine_tending.yaml --duration "$seconds" $4 \
    >"$out/fake_person.json" 2>"$out/fake_person.log" &
  PERSON=$!
  sleep 3  # the person is simulated once before it streams
}

start_fake_devices() {
  start_fake_sensors "$@"
  (sleep 0.5 && "$DF" fake-robot --q0-deg 70,20,-10,0,70,0 --duration "$2" \
    --report "$1/robot_report.json" >"$1/fake_robot.log" 2>&1) &
  ROBOT=$!
}
