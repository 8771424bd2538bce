# The paper's experiment with a slow body tracker: 0.25 s latency at 15 Hz
# (measured body-tracking latencies are 0.12-0.25 s). max_obstacle_age_s is
# left out, so the stale bound follows the tracker (latency + 3 frames + one
# cycle = 0.454 s), and the field sees the person grown by how far they may
# have walked since the capture (supervisor.age_growth_mps, docs/ssm.md).
name: slow_tracker
robot: irb140
duration_s: 110
seed: 7
period_s: 0.004
start_q_deg: [70, 20, -10, 0, 70, 0]   # above the place: each cycle starts with the long move to the pick-up

supervisor:
  df_sup: 42.0
  df_inf: 30.0
  min_suspension_s: 1.0
  gamma_ramp_s: 0.3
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
  velocity_scale: 0.5   # a collaborative cell: half the IRB 140's joint speeds
  beta: 10.0            # a stronger kinetic brake than the default (docs/generator.md)
  max_brake: 60.0

static_obstacles: cell/machine_tending_cell.yaml   # the storage station, the machine and its table

arm: {delay_s: 0.012, natural_frequency_hz: 8.0, damping_ratio: 0.9}

person:
  start: [1.5, -3.0]
  heading_deg: 90
  height: 1.75
  radii: {upper_arm: 0.06, forearm: 0.05, head: 0.12}
  min_confidence: 0.5
  tracker: {rate_hz: 15, latency_s: 0.25, noise_m: 0.01, dropout: 0.02, low_confidence: 0.005}
  timeline:
    # First visit: walk in towards the pick-up station, stop at a distance,
    # step closer and reach towards the station, then leave.
    - {at: 20, walk_to: [1.2, -1.6], speed: 1.1, face_deg: 135}
    - {at: 25, walk_to: [0.65, -0.8], speed: 0.8, face_deg: 135}
    - {at: 28, reach: [0.45, -0.6, 0.9], arm: right, duration_s: 1.0}
    - {at: 31, lower_arm: right, duration_s: 1.0}
    - {at: 33, walk_to: [1.5, -3.0], speed: 1.2}
    # Second visit.
    - {at: 55, walk_to: [1.2, -1.6], speed: 1.1, face_deg: 135}
    - {at: 60, walk_to: [0.65, -0.8], speed: 0.8, face_deg: 135}
    - {at: 63, reach: [0.45, -0.6, 0.9], arm: right, duration_s: 1.0}
    - {at: 66, lower_arm: right, duration_s: 1.0}
    - {at: 68, walk_to: [1.5, -3.0], speed: 1.2}
