# Episode 0 of campaign machine_tending (campaigns/machine_tending.yaml) under danger_field+ssm, from scenarios/machine_tending.yaml.
# Replay it: dangerfield sim THIS_FILE
name: machine_tending episode 0
robot: irb140
duration_s: 240
seed: 1
period_s: 0.004
start_q_deg: [70, 20, -10, 0, 70, 0]
supervisor:
  df_sup: 25.0
  df_inf: 18.0
  min_suspension_s: 1.0
  gamma_ramp_s: 1.0
  recovery_hold_s: 1.0
task:
  cycles: 3
  waypoints:
    - {name: lift_at_place, q_deg: [70, 20, -10, 0, 70, 0], dwell_s: 1.0}
    - {name: above_pick, q_deg: [-60, 20, -10, 0, 70, 0], dwell_s: 0.5}
    - {name: pick, q_deg: [-60, 38, -8, 0, 60, 0], dwell_s: 8.0}
    - {name: lift_at_pick, q_deg: [-60, 20, -10, 0, 70, 0], dwell_s: 0.0}
    - {name: above_place, q_deg: [70, 20, -10, 0, 70, 0], dwell_s: 0.5}
    - {name: place, q_deg: [70, 38, -8, 0, 60, 0], dwell_s: 8.0}
generator:
  velocity_scale: 0.5
  beta: 10.0
  max_brake: 60.0
static_obstacles: ../../../scenarios/cell/machine_tending_cell.yaml
arm: {delay_s: 0.012, natural_frequency_hz: 8.0, damping_ratio: 0.9}
ssm: {stop_delay_s: 0.032, guard_margin_m: 0.04}
controller: danger_field+ssm
people:
  - start: [3.5, -1.5]
    heading_deg: -180
    height: 2
    radii: {upper_arm: 0.06, forearm: 0.05, head: 0.12}
    min_confidence: 0.5
    timeline:
      - {at: 0, walk_to: [0.624, 1.1977], speed: 0.5, face_deg: 181.8372}
      - {at: 7.9864, reach: [0.4052, 1.4029, 1.3752], arm: right, duration_s: 0.3333}
      - {at: 8.5531, lower_arm: right, duration_s: 0.3333}
      - {at: 8.8864, walk_to: [3.5, -1.5], speed: 0.5}
      - {at: 16.7729, walk_to: [0.624, 1.1977], speed: 0.5, face_deg: 181.8372}
      - {at: 24.7593, reach: [0.4052, 1.4029, 1.3752], arm: right, duration_s: 0.3333}
      - {at: 25.326, lower_arm: right, duration_s: 0.3333}
      - {at: 25.6593, walk_to: [3.5, -1.5], speed: 0.5}
    tracker: {rate_hz: 15, latency_s: 0.03, noise_m: 0.02, dropout: 0.0106, low_confidence: 0.003, loss_per_min: 0.5, loss_s: 0.7229, layout: nite15}
  - start: [-0.4777, -3.5]
    heading_deg: 90
    height: 1.5
    radii: {upper_arm: 0.06, forearm: 0.05, head: 0.12}
    min_confidence: 0.5
    timeline:
      - {at: 0, walk_to: [0.1432, -0.0711], speed: 1.6595, face_deg: 34.7357}
      - {at: 10.1383, walk_to: [-0.4777, -3.5], speed: 1.6595}
      - {at: 21.3282, walk_to: [0.1432, -0.0711], speed: 1.6595, face_deg: 34.7357}
      - {at: 31.4665, walk_to: [-0.4777, -3.5], speed: 1.6595}
    tracker: {rate_hz: 15, latency_s: 0.03, noise_m: 0.02, dropout: 0.0106, low_confidence: 0.003, loss_per_min: 0.5, loss_s: 0.7229, layout: nite15}
