# Two people at once: the machine-tending cell, an operator who comes to the
# pick-up side and stays, and a passer-by who crosses the cell in front of the
# arm; each has their own tracker (docs/ssm.md compares the controllers).
name: two_people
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

people:
  - start: [2.5, -2.0]     # the operator
    heading_deg: 140
    tracker: {rate_hz: 30, latency_s: 0.05, noise_m: 0.01, dropout: 0.02}
    timeline:
      - {at: 2, walk_to: [1.3, -1.3], speed: 1.0, face_deg: 135}
      - {at: 50, walk_to: [2.5, -2.0], speed: 1.0}
  - start: [1.6, 3.0]      # the passer-by
    heading_deg: -90
    height: 1.65
    tracker: {rate_hz: 30, latency_s: 0.05, noise_m: 0.01, dropout: 0.02}
    timeline:
      - {at: 12, walk_to: [1.6, -3.0], speed: 1.4}
      - {at: 40, walk_to: [1.6, 3.0], speed: 1.4}
