# A cell on loopback for the tests: the fake robot starts at [0, 20, -10, 0, 70, 0] deg.
robot: irb140
period_s: 0.004
egm:
  bind: 127.0.0.1:0
  allowed: [127.0.0.1]
  session_timeout_s: 0.5   # a shared CI machine may starve a thread for a while
  reply_deadline_s: 0.003
supervisor:
  df_sup: 42.0
  df_inf: 30.0
  min_suspension_s: 0.5
  recovery_hold_s: 0.5
generator:
  velocity_scale: 0.5
task:
  cycles: 100
  waypoints:
    - {name: left, q_deg: [-30, 20, -10, 0, 70, 0], dwell_s: 0.2}
    - {name: right, q_deg: [30, 20, -10, 0, 70, 0], dwell_s: 0.2}
