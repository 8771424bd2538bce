# A person standing by the path: the machine-tending cell, and a person who
# stands still 0.4 m from the tool's path midway between the stations for 34 s,
# then leaves (docs/ssm.md compares the controllers).
name: still_person
robot: irb140
duration_s: 90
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
  cycles: 2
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
  start: [3.0, 0.0]
  heading_deg: 180
  tracker: {rate_hz: 30, latency_s: 0.05, noise_m: 0.01, dropout: 0.02, low_confidence: 0.005}
  timeline:
    - {at: 1, walk_to: [1.0, 0.0], speed: 1.2, face_deg: 180}
    - {at: 36, walk_to: [3.0, 0.0], speed: 1.2}
