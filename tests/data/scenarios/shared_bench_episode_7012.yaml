# Episode 7012 of the shared-bench campaign under danger_field (docs/campaigns/shared_bench_35/cases/):
# suspended 6 mm above the bench beside a person, the brake's uncapped step crept it into the bench.
name: shared_bench episode 7012
robot: iiwa14
duration_s: 400
end_when_done: true
seed: 263877228
period_s: 0.004
floor_z_m: -1.0
start_q_deg: [-60, 42, 0, -86, 0, 50, 0]
supervisor:
  df_sup: 42.0
  df_inf: 30.0
  min_suspension_s: 1.0
  gamma_ramp_s: 0.3
  recovery_hold_s: 1.0
task:
  cycles: 4
  waypoints:
    - {name: above_pick, q_deg: [-60, 42, 0, -86, 0, 50, 0], dwell_s: 0.2}
    - {name: pick, q_deg: [-60, 53, 0, -94, 0, 34, 0], dwell_s: 1.0}
    - {name: lift_at_pick, q_deg: [-60, 42, 0, -86, 0, 50, 0], dwell_s: 0.0}
    - {name: above_place, q_deg: [60, 42, 0, -86, 0, 50, 0], dwell_s: 0.2}
    - {name: place, q_deg: [60, 53, 0, -94, 0, 34, 0], dwell_s: 1.0}
    - {name: lift_at_place, q_deg: [60, 42, 0, -86, 0, 50, 0], dwell_s: 0.0}
generator:
  velocity_scale: 0.5
  beta: 10.0
  max_brake: 60.0
  k_d: 30.0
  guard_alpha: 1.0
  guard_beta: 0.0
static_obstacles: ../../../scenarios/cell/shared_bench_cell.yaml
arm: {delay_s: 0.012, natural_frequency_hz: 8.0, damping_ratio: 0.9}
ssm: {guard_margin_m: 0.04}
controller: danger_field
people:
  - start: [3.5, 1.0309]
    heading_deg: -180
    height: 1.7971
    radii: {upper_arm: 0.06, forearm: 0.05, head: 0.12}
    min_confidence: 0.5
    timeline:
      - {at: 0, walk_to: [1.2975, -0.4059], speed: 1.4847, face_deg: -161.1343}
      - {at: 3.6519, reach: [1.0166, -0.6409, 0.2286], arm: right, duration_s: 0.7416}
      - {at: 6.1305, lower_arm: right, duration_s: 0.7416}
      - {at: 31.4993, reach: [0.9794, -0.6503, 0.2286], arm: left, duration_s: 0.7345}
      - {at: 33.9331, lower_arm: left, duration_s: 0.7345}
      - {at: 36.3463, reach: [1.0178, -0.5641, 0.2286], arm: right, duration_s: 0.6234}
      - {at: 39.1012, lower_arm: right, duration_s: 0.6234}
      - {at: 44.8388, reach: [0.9939, -0.6351, 0.2286], arm: left, duration_s: 0.6709}
      - {at: 50.0607, lower_arm: left, duration_s: 0.6709}
      - {at: 62.2606, reach: [0.9986, -0.6284, 0.2286], arm: right, duration_s: 1.1532}
      - {at: 66.6298, lower_arm: right, duration_s: 1.1532}
      - {at: 69.1774, reach: [1.0081, -0.5789, 0.2286], arm: left, duration_s: 1.0131}
      - {at: 72.5552, lower_arm: left, duration_s: 1.0131}
      - {at: 73.6216, reach: [0.6687, -0.4082, 0.2286], arm: right, duration_s: 0.7508}
      - {at: 78.7291, lower_arm: right, duration_s: 0.7508}
      - {at: 81.8302, reach: [0.9849, -0.5932, 0.2286], arm: left, duration_s: 0.8093}
      - {at: 86.9721, lower_arm: left, duration_s: 0.8093}
      - {at: 88.8724, reach: [1.0293, -0.598, 0.2286], arm: right, duration_s: 0.6735}
      - {at: 92.4316, lower_arm: right, duration_s: 0.6735}
      - {at: 94.679, reach: [0.6563, -0.3757, 0.2286], arm: left, duration_s: 0.8323}
      - {at: 98.3186, lower_arm: left, duration_s: 0.8323}
      - {at: 100.9815, reach: [0.6749, -0.3719, 0.2286], arm: right, duration_s: 1.033}
      - {at: 103.875, lower_arm: right, duration_s: 1.033}
      - {at: 105.1844, reach: [0.6808, -0.42, 0.2286], arm: left, duration_s: 0.6437}
      - {at: 107.9075, lower_arm: left, duration_s: 0.6437}
      - {at: 111.0159, reach: [0.651, -0.406, 0.2286], arm: right, duration_s: 0.6152}
      - {at: 115.0435, lower_arm: right, duration_s: 0.6152}
      - {at: 121.5859, reach: [1.0097, -0.5494, 0.2286], arm: left, duration_s: 0.9234}
      - {at: 125.1254, lower_arm: left, duration_s: 0.9234}
      - {at: 132.0179, reach: [0.9752, -0.6408, 0.2286], arm: right, duration_s: 0.645}
      - {at: 136.3441, lower_arm: right, duration_s: 0.645}
      - {at: 138.532, reach: [0.9851, -0.6493, 0.2286], arm: left, duration_s: 1.004}
      - {at: 141.3309, lower_arm: left, duration_s: 1.004}
      - {at: 143.1533, reach: [0.9491, -0.6147, 0.2286], arm: right, duration_s: 0.7089}
      - {at: 146.9272, lower_arm: right, duration_s: 0.7089}
      - {at: 151.3382, reach: [1.0104, -0.646, 0.2286], arm: left, duration_s: 0.7087}
      - {at: 154.2326, lower_arm: left, duration_s: 0.7087}
      - {at: 156.1904, reach: [0.9878, -0.544, 0.2286], arm: right, duration_s: 0.6437}
      - {at: 159.1871, lower_arm: right, duration_s: 0.6437}
      - {at: 162.2288, reach: [0.6773, -0.3993, 0.2286], arm: left, duration_s: 0.8008}
      - {at: 166.9847, lower_arm: left, duration_s: 0.8008}
      - {at: 170.233, reach: [0.9982, -0.5569, 0.2286], arm: right, duration_s: 1.0385}
      - {at: 175.5369, lower_arm: right, duration_s: 1.0385}
      - {at: 177.1456, reach: [1.0514, -0.6156, 0.2286], arm: left, duration_s: 0.8051}
      - {at: 180.709, lower_arm: left, duration_s: 0.8051}
      - {at: 182.9479, reach: [1.0132, -0.5938, 0.2286], arm: right, duration_s: 1.1896}
      - {at: 187.3137, lower_arm: right, duration_s: 1.1896}
      - {at: 192.8671, reach: [1.0052, -0.6023, 0.2286], arm: left, duration_s: 0.743}
      - {at: 197.1959, lower_arm: left, duration_s: 0.743}
      - {at: 199.9611, reach: [0.9511, -0.622, 0.2286], arm: right, duration_s: 1.0742}
      - {at: 203.7085, lower_arm: right, duration_s: 1.0742}
      - {at: 218.5587, reach: [0.9557, -0.6186, 0.2286], arm: left, duration_s: 0.9631}
      - {at: 223.0904, lower_arm: left, duration_s: 0.9631}
      - {at: 224.1576, reach: [0.9701, -0.5678, 0.2286], arm: right, duration_s: 0.9392}
      - {at: 226.8757, lower_arm: right, duration_s: 0.9392}
      - {at: 230.0628, reach: [0.9671, -0.6064, 0.2286], arm: left, duration_s: 0.9004}
      - {at: 234.3824, lower_arm: left, duration_s: 0.9004}
      - {at: 238.6015, reach: [0.676, -0.3844, 0.2286], arm: right, duration_s: 1.0121}
      - {at: 241.7766, lower_arm: right, duration_s: 1.0121}
      - {at: 243.9717, reach: [1.0348, -0.6072, 0.2286], arm: left, duration_s: 0.8393}
      - {at: 248.4007, lower_arm: left, duration_s: 0.8393}
      - {at: 254.1984, walk_to: [3.5, 1.0309], speed: 1.4847}
    tracker: {rate_hz: 27.7598, latency_s: 0.2332, noise_m: 0.002, dropout: 0.0139, low_confidence: 0.0029, loss_per_min: 0.1174, loss_s: 0.278, layout: nite15}
