# The paper's experiment (Section IV, DESIGN.md sec. 6): the IRB 140 takes a
# workpiece from a storage station and carries it to a place on the other side
# of its workspace, 3 cycles. In the 2nd and 3rd cycles a person walks in
# towards the pick-up station (at about t = 20 s and t = 55 s) and leaves again.
name: machine_tending
robot: irb140
duration_s: 110
seed: 7
period_s: 0.004
start_q_deg: [70, 20, -10, 0, 70, 0]   # above the place: each cycle starts with the long move to the pick-up

supervisor:
  # The paper's person's 25 and 18, times 1.7: the legs add about 70 % to the
  # field of a person 1-2 m from the arm (docs/ssm.md, "The person's body").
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
    - {name: pick, q_deg: [-60, 38, -8, 0, 60, 0], dwell_s: 8.0}
    - {name: lift_at_pick, q_deg: [-60, 20, -10, 0, 70, 0], dwell_s: 0.0}
    - {name: above_place, q_deg: [70, 20, -10, 0, 70, 0], dwell_s: 0.5}
    - {name: place, q_deg: [70, 38, -8, 0, 60, 0], dwell_s: 8.0}

generator:
  velocity_scale: 0.5   # a collaborative cell: half the IRB 140's joint speeds
  beta: 10.0            # a stronger kinetic brake than the default (docs/generator.md)
  max_brake: 60.0
  # danger_field+ssm's gains, tuned by the campaign (docs/campaigns/machine_tending_tune/):
  # `dangerfield campaign campaigns/machine_tending.yaml --tune generator.guard_alpha=0:3
  # --tune generator.guard_beta=0:10 --tune generator.k_d=15:60 --tune supervisor.df_sup=30:80
  # --objective throughput --budget 24 --tune-episodes 40 --train-seed 2026 --check-seed 4242`:
  # no point of the box beat these (train -0.04 %, check on 200 other episodes -0.20 %
  # [-0.41, +0.00] against ssm, 0 contacts, 0 s of S < S_p), so they stay.
  guard_alpha: 0.0
  guard_beta: 0.0
  k_d: 30.0

static_obstacles: cell/machine_tending_cell.yaml   # the storage station, the machine and its table

arm: {delay_s: 0.012, natural_frequency_hz: 8.0, damping_ratio: 0.9}

person:
  start: [1.5, -3.0]
  heading_deg: 90
  height: 1.75
  radii: {upper_arm: 0.06, forearm: 0.05, head: 0.12}
  min_confidence: 0.5
  tracker: {rate_hz: 30, latency_s: 0.05, noise_m: 0.01, dropout: 0.02, low_confidence: 0.005}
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

# ssm.stop_delay_s follows the simulated arm (its delay, lag and coast: 0.048 s; docs/ssm.md).
# The guards keep 4 cm beyond S_p for the next frame's noise (3 sigma sqrt 2 at about
# 1 cm per coordinate; docs/campaigns.md).
ssm: {guard_margin_m: 0.04}
