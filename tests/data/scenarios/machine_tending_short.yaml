# A shortened copy of scenarios/machine_tending.yaml for the tests (shorter
# dwells, earlier visits). The paper's experiment (Section IV, docs/design.md sec. 6): the IRB 140 takes a
# workpiece from a storage station and carries it to a place on the other side
# of its workspace, 3 cycles. In the 2nd and 3rd cycles a person walks in
# towards the pick-up station (at about t = 13 s and t = 33 s) and leaves again.
name: machine_tending_short
robot: irb140
duration_s: 70
seed: 7
period_s: 0.004
start_q_deg: [70, 20, -10, 0, 70, 0]   # above the place: each cycle starts with the long move to the pick-up

supervisor:
  df_sup: 42.0
  df_inf: 30.0
  min_suspension_s: 1.0
  gamma_ramp_s: 0.3
  max_obstacle_age_s: 0.2
  recovery_hold_s: 1.0

task:
  cycles: 3
  waypoints:
    - {name: lift_at_place, q_deg: [70, 20, -10, 0, 70, 0], dwell_s: 1.0}
    - {name: above_pick, q_deg: [-60, 20, -10, 0, 70, 0], dwell_s: 0.5}
    - {name: pick, q_deg: [-60, 38, -8, 0, 60, 0], dwell_s: 2.0}
    - {name: lift_at_pick, q_deg: [-60, 20, -10, 0, 70, 0], dwell_s: 0.0}
    - {name: above_place, q_deg: [70, 20, -10, 0, 70, 0], dwell_s: 0.5}
    - {name: place, q_deg: [70, 38, -8, 0, 60, 0], dwell_s: 2.0}

generator:
  velocity_scale: 0.5   # a collaborative cell: half the IRB 140's joint speeds
  beta: 10.0            # a stronger kinetic brake than the default (docs/generator.md)
  max_brake: 60.0

static_obstacles: ../../../scenarios/cell/machine_tending_cell.yaml   # the storage station, the machine and its table

arm: {delay_s: 0.012, natural_frequency_hz: 8.0, damping_ratio: 0.9}

person:
  start: [1.5, -3.0]
  heading_deg: 90
  height: 1.75
  radii: {upper_arm: 0.06, forearm: 0.05, head: 0.12}
  min_confidence: 0.5
  tracker: {rate_hz: 30, latency_s: 0.05, noise_m: 0.01, dropout: 0.02, low_confidence: 0.005}
  timeline:
    - {at: 13, walk_to: [1.2, -1.6], speed: 1.1, face_deg: 135}
    - {at: 18, walk_to: [0.65, -0.8], speed: 0.8, face_deg: 135}
    - {at: 21, reach: [0.45, -0.6, 0.9], arm: right, duration_s: 1.0}
    - {at: 24, lower_arm: right, duration_s: 1.0}
    - {at: 26, walk_to: [1.5, -3.0], speed: 1.2}
    - {at: 33, walk_to: [1.2, -1.6], speed: 1.1, face_deg: 135}
    - {at: 38, walk_to: [0.65, -0.8], speed: 0.8, face_deg: 135}
    - {at: 41, reach: [0.45, -0.6, 0.9], arm: right, duration_s: 1.0}
    - {at: 44, lower_arm: right, duration_s: 1.0}
    - {at: 46, walk_to: [1.5, -3.0], speed: 1.2}
