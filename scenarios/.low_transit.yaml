name: low_transit
robot: irb140
duration_s: 40
seed: 5
period_s: 0.004
start_q_deg: [-40, 60, -20, 0, 50, 0]
generator:
  velocity_scale: 0.5
supervisor:
  df_sup: 42.0
  df_inf: 30.0
task:
  cycles: 2
  waypoints:
    - {name: a, q_deg: [40, 60, -20, 0, 50, 0], dwell_s: 0.5}
    - {name: b, q_deg: [-40, 60, -20, 0, 50, 0], dwell_s: 0.5}
person:
  start: [0.76, 0.0]
  heading_deg: 180
  height: 1.75
  tracker: {rate_hz: 30, latency_s: 0.05, noise_m: 0.005}
  timeline: []
