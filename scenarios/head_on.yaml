# Head on: a person walks into the robot's path between the pick-up and the
# place station and stands there for 10 s before leaving.
name: head_on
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
  start: [3.0, 0.5]
  heading_deg: 180
  tracker: {rate_hz: 30, latency_s: 0.05, noise_m: 0.01, dropout: 0.02, low_confidence: 0.005}
  timeline:
    - {at: 4, walk_to: [0.75, 0.05], speed: 1.2, face_deg: 180}
    - {at: 18, walk_to: [3.0, 0.5], speed: 1.2}
