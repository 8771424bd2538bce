# A cell on one machine, against the simulated devices (README, `dangerfield
# run`): `dangerfield fake-robot`, `fake-ft` and `fake-person` on loopback.
# The task is the paper's machine tending (scenarios/machine_tending.yaml);
# start the fake robot at its first waypoint: --q0-deg 70,20,-10,0,70,0.
robot: irb140
period_s: 0.004
duration_s: 0          # until Ctrl-C or the task is done
stop_when_done: true

egm:
  bind: 127.0.0.1:6511
  allowed: [127.0.0.1:6510]   # fake-robot's default --bind; a real controller: its ADDRESS:PORT
  force_layout: ignore
  session_timeout_s: 0.1
  reply_deadline_s: 0.002

netft:
  sensor: 127.0.0.1:49152
  bind: 127.0.0.1:0
  counts_per_force: 1000000
  counts_per_torque: 1000000
  max_age_s: 0.05
  max_force_n: 580       # the rated range of the sensor (here: a Mini45's Fz)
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

# The fixed obstacles of the cell (the storage station, the machine and its
# table), shared with the machine-tending scenarios.
static_obstacles: ../scenarios/cell/machine_tending_cell.yaml

task:
  cycles: 3
  waypoints:
    - {name: lift_at_place, q_deg: [70, 20, -10, 0, 70, 0], dwell_s: 1.0}
    - {name: above_pick, q_deg: [-60, 20, -10, 0, 70, 0], dwell_s: 0.5}
    - {name: pick, q_deg: [-60, 38, -8, 0, 60, 0], dwell_s: 8.0}
    - {name: lift_at_pick, q_deg: [-60, 20, -10, 0, 70, 0], dwell_s: 0.0}
    - {name: above_place, q_deg: [70, 20, -10, 0, 70, 0], dwell_s: 0.5}
    - {name: place, q_deg: [70, 38, -8, 0, 60, 0], dwell_s: 8.0}
