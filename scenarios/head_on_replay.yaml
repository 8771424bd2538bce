# head_on.yaml with its person replayed from a recording in the skeleton
# stream format (docs/skeleton_stream.md), made with
#   dangerfield sim scenarios/head_on.yaml --record-person scenarios/recordings/head_on_person.jsonl
# Head on: a person walks into the robot's path between the pick-up and the
# place station and stands there for 10 s before leaving.
name: head_on_replay
robot: irb140
duration_s: 35
seed: 5
period_s: 0.004
start_q_deg: [-60, 20, -10, 0, 70, 0]

generator:
  velocity_scale: 0.5
  beta: 10.0
  max_brake: 60.0

supervisor:
  df_sup: 42.0
  df_inf: 30.0
  min_suspension_s: 1.0
  gamma_ramp_s: 0.3
  max_obstacle_age_s: 0.2
  recovery_hold_s: 1.0

task:
  cycles: 2
  waypoints:
    - {name: above_pick, q_deg: [-60, 20, -10, 0, 70, 0], dwell_s: 1.0}
    - {name: above_place, q_deg: [70, 20, -10, 0, 70, 0], dwell_s: 1.0}

person:
  replay: recordings/head_on_person.jsonl
  layout: nite15
