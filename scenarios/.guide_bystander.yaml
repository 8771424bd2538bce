name: guide_bystander
robot: irb140
duration_s: 30
seed: 3
period_s: 0.004
start_q_deg: [0, 20, -70, 0, 70, 0]
generator:
  velocity_scale: 0.5
supervisor:
  df_sup: 42.0
  df_inf: 30.0
  min_suspension_s: 1.0
  gamma_ramp_s: 1.0
  max_obstacle_age_s: 0.2
  recovery_hold_s: 1.0
task:
  cycles: 1
  waypoints:
    - {name: left, q_deg: [-30, 20, -70, 0, 70, 0], dwell_s: 2.0}
    - {name: right, q_deg: [30, 20, -70, 0, 70, 0], dwell_s: 4.0}
hand: {stiffness: 800, damping: 60, max_force: 150}
people:
  - start: [2.5, 0.0]
    heading_deg: 180
    tracker: {rate_hz: 30, latency_s: 0.05, noise_m: 0.005}
    timeline:
      - {at: 6, walk_to: [0.8, 0.0], speed: 1.0, face_deg: 180}
      - {at: 10, guide_to: [0.45, 0.6, 1.0], arm: right, duration_s: 4.0}
      - {at: 17, release: right, duration_s: 0.8}
      - {at: 18.5, walk_to: [2.5, 0.0], speed: 1.2}
  - start: [0.45, 1.6]
    heading_deg: -90
    tracker: {rate_hz: 30, latency_s: 0.05, noise_m: 0.005}
    timeline:
      - {at: 6, walk_to: [0.43, 0.75], speed: 0.8, face_deg: -90}
      - {at: 11, reach: [0.40, 0.27, 0.96], arm: left, duration_s: 1.0}
      - {at: 16, lower_arm: left, duration_s: 1.0}
      - {at: 18.5, walk_to: [0.45, 2.5], speed: 1.2}
