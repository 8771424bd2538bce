# A UR5e cell on one machine, against the simulated devices (README, `make
# cell-demo-ur`): `dangerfield fake-ur` (RTDE and the script port), `fake-ft`
# and `fake-person` on loopback. The task is machine tending, taught for the
# UR5e: pick at one side, place at the other, dwelling at each. Start the fake
# controller at the first waypoint: --q0-deg 70,-90,90,-90,-90,0.
# A real controller: docs/drivers.md, "Universal Robots over RTDE".
robot: ur5e
period_s: 0.002        # the e-Series' 500 Hz: one state and one target per controller cycle
duration_s: 0          # until Ctrl-C or the task is done
stop_when_done: true

rtde:
  controller: 127.0.0.1:30004      # the controller's address and RTDE port; the only peer
  script_port: 30002               # the secondary interface takes the servo program
  keepalive_register: 24           # input_int_register_24 (output_int_register_24: its echo)
  first_double_register: 24        # input_double_register_24..29: the joint targets (rad)
  script: urscript/dangerfield_servo.script
  servoj: {lookahead_s: 0.1, gain: 300}
  keepalive_timeout_s: 0.1         # the program stops the arm after this long unfed
  stop_deceleration: 3.0           # stopj's deceleration (rad/s^2)
  reconnect_s: 1.0
  reply_deadline_s: 0.004          # two controller cycles: servoj applies a late target at its next
  joint_tolerance_deg: 1.0
  max_consecutive_invalid: 3

netft:
  sensor: 127.0.0.1:49152
  bind: 127.0.0.1:0
  counts_per_force: 1000000
  counts_per_torque: 1000000
  max_age_s: 0.05
  max_force_n: 580
  max_torque_nm: 20
  bias_s: 0.2
  tool: {mass_kg: 0.0, center_of_gravity: [0, 0, 0]}
  sensor_in_tool: {position: [0, 0, 0], rpy_deg: [0, 0, 0]}

tracker:
  bind: 127.0.0.1:5005
  allowed: [127.0.0.1:5006]   # fake-person's default --bind
  layout: nite15
  latency_s: 0.05
  radii: {upper_arm: 0.06, forearm: 0.05, head: 0.12}
  min_confidence: 0.5

realtime:
  fifo_priority: 80      # refused without CAP_SYS_NICE: a warning, then normal scheduling
  lock_memory: true

supervisor:
  df_sup: 42.0
  df_inf: 30.0
  min_suspension_s: 1.0
  gamma_ramp_s: 0.3
  max_obstacle_age_s: 0.2
  recovery_hold_s: 1.0

generator:
  velocity_scale: 0.5
  beta: 10.0
  max_brake: 60.0

task:
  cycles: 3
  waypoints:
    - {name: lift_at_place, q_deg: [70, -90, 90, -90, -90, 0], dwell_s: 1.0}
    - {name: above_pick, q_deg: [-60, -90, 90, -90, -90, 0], dwell_s: 0.5}
    - {name: pick, q_deg: [-60, -75, 100, -115, -90, 0], dwell_s: 8.0}
    - {name: lift_at_pick, q_deg: [-60, -90, 90, -90, -90, 0], dwell_s: 0.0}
    - {name: above_place, q_deg: [70, -90, 90, -90, -90, 0], dwell_s: 0.5}
    - {name: place, q_deg: [70, -75, 100, -115, -90, 0], dwell_s: 8.0}
