# A shared bench: a KUKA LBR iiwa 14 on a bench moves parts from a fixture
# on its right (-y) to one on its left (+y) and back, 4 cycles; a person
# stands at the bench's front, 1.3 m from the arm's base and beside its path,
# and works there for the whole run: their hands move over their part of the
# bench and reach into the shared area in front of the arm now and then
# (docs/generator.md, "A shared bench").
name: shared_bench
robot: iiwa14
duration_s: 400
end_when_done: true
seed: 35
period_s: 0.004
floor_z_m: -1.0   # a 0.9 m bench and the arm's 0.1 m mounting plate
start_q_deg: [-60, 42, 0, -86, 0, 50, 0]   # above the pick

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

static_obstacles: cell/shared_bench_cell.yaml

arm: {delay_s: 0.012, natural_frequency_hz: 8.0, damping_ratio: 0.9}

person:
  start: [2.8, 0.55]
  heading_deg: 180
  height: 1.75
  radii: {upper_arm: 0.06, forearm: 0.05, head: 0.12}
  min_confidence: 0.5
  tracker: {rate_hz: 30, latency_s: 0.08, noise_m: 0.01, dropout: 0.01, low_confidence: 0.002}
  # scripts/shared_bench_timeline.py --seed 35 --until 390
  timeline:
    - {at: 1, walk_to: [1.30, 0.55], speed: 1.0, face_deg: 180}
    - {at: 5.0, reach: [1.00, 0.74, 0.06], arm: left, duration_s: 1.18}
    - {at: 8.3, lower_arm: left, duration_s: 1.18}
    - {at: 11.9, reach: [0.90, 0.51, 0.14], arm: left, duration_s: 0.95}
    - {at: 15.3, lower_arm: left, duration_s: 0.95}
    - {at: 17.7, reach: [0.73, 0.12, 0.06], arm: left, duration_s: 1.01}
    - {at: 19.8, lower_arm: left, duration_s: 1.01}
    - {at: 21.9, reach: [0.59, -0.02, 0.26], arm: right, duration_s: 0.65}
    - {at: 23.9, lower_arm: right, duration_s: 0.65}
    - {at: 25.2, reach: [1.01, 0.79, 0.10], arm: left, duration_s: 0.84}
    - {at: 27.8, lower_arm: left, duration_s: 0.84}
    - {at: 29.8, reach: [0.95, 0.69, 0.18], arm: left, duration_s: 1.1}
    - {at: 33.3, lower_arm: left, duration_s: 1.1}
    - {at: 36.2, reach: [1.02, 0.55, 0.14], arm: right, duration_s: 0.76}
    - {at: 39.2, lower_arm: right, duration_s: 0.76}
    - {at: 41.0, reach: [0.85, 0.65, 0.02], arm: left, duration_s: 1.17}
    - {at: 43.5, lower_arm: left, duration_s: 1.17}
    - {at: 45.5, reach: [0.85, 0.56, 0.17], arm: left, duration_s: 0.7}
    - {at: 48.7, lower_arm: left, duration_s: 0.7}
    - {at: 50.6, reach: [0.86, 0.53, 0.10], arm: right, duration_s: 0.97}
    - {at: 53.7, lower_arm: right, duration_s: 0.97}
    - {at: 55.6, reach: [1.03, 0.39, 0.16], arm: left, duration_s: 0.65}
    - {at: 58.3, lower_arm: left, duration_s: 0.65}
    - {at: 60.4, reach: [1.01, 0.35, 0.18], arm: right, duration_s: 0.99}
    - {at: 62.6, lower_arm: right, duration_s: 0.99}
    - {at: 65.8, reach: [1.03, 0.42, 0.09], arm: left, duration_s: 0.75}
    - {at: 69.2, lower_arm: left, duration_s: 0.75}
    - {at: 71.2, reach: [0.93, 0.56, 0.14], arm: right, duration_s: 0.71}
    - {at: 74.5, lower_arm: right, duration_s: 0.71}
    - {at: 77.5, reach: [1.03, 0.39, 0.19], arm: right, duration_s: 0.91}
    - {at: 80.9, lower_arm: right, duration_s: 0.91}
    - {at: 84.0, reach: [0.90, 0.42, 0.08], arm: left, duration_s: 0.75}
    - {at: 86.2, lower_arm: left, duration_s: 0.75}
    - {at: 88.9, reach: [1.00, 0.42, 0.09], arm: left, duration_s: 0.87}
    - {at: 91.9, lower_arm: left, duration_s: 0.87}
    - {at: 95.5, reach: [0.70, 0.11, 0.15], arm: left, duration_s: 0.94}
    - {at: 97.9, lower_arm: left, duration_s: 0.94}
    - {at: 101.3, reach: [0.96, 0.37, 0.06], arm: right, duration_s: 1.2}
    - {at: 103.7, lower_arm: right, duration_s: 1.2}
    - {at: 106.4, reach: [0.97, 0.73, 0.17], arm: left, duration_s: 0.86}
    - {at: 109.0, lower_arm: left, duration_s: 0.86}
    - {at: 110.4, reach: [0.67, 0.01, 0.24], arm: left, duration_s: 0.88}
    - {at: 112.5, lower_arm: left, duration_s: 0.88}
    - {at: 115.3, reach: [0.91, 0.69, 0.12], arm: right, duration_s: 0.73}
    - {at: 117.7, lower_arm: right, duration_s: 0.73}
    - {at: 120.1, reach: [1.00, 0.38, 0.02], arm: left, duration_s: 1.07}
    - {at: 122.9, lower_arm: left, duration_s: 1.07}
    - {at: 124.5, reach: [0.87, 0.52, 0.20], arm: right, duration_s: 0.65}
    - {at: 126.9, lower_arm: right, duration_s: 0.65}
    - {at: 128.8, reach: [0.91, 0.44, 0.09], arm: right, duration_s: 0.64}
    - {at: 131.4, lower_arm: right, duration_s: 0.64}
    - {at: 133.0, reach: [0.77, 0.18, 0.21], arm: right, duration_s: 0.73}
    - {at: 134.8, lower_arm: right, duration_s: 0.73}
    - {at: 136.7, reach: [0.60, 0.37, 0.12], arm: left, duration_s: 0.71}
    - {at: 140.0, lower_arm: left, duration_s: 0.71}
    - {at: 141.9, reach: [0.95, 0.37, 0.14], arm: left, duration_s: 0.8}
    - {at: 145.4, lower_arm: left, duration_s: 0.8}
    - {at: 149.2, reach: [1.04, 0.43, 0.06], arm: right, duration_s: 1.14}
    - {at: 153.0, lower_arm: right, duration_s: 1.14}
    - {at: 155.2, reach: [0.87, 0.43, 0.03], arm: right, duration_s: 0.77}
    - {at: 157.9, lower_arm: right, duration_s: 0.77}
    - {at: 159.5, reach: [0.95, 0.56, 0.06], arm: right, duration_s: 1.2}
    - {at: 162.9, lower_arm: right, duration_s: 1.2}
    - {at: 165.8, reach: [0.92, 0.76, 0.03], arm: right, duration_s: 0.95}
    - {at: 169.3, lower_arm: right, duration_s: 0.95}
    - {at: 172.3, reach: [0.99, 0.38, 0.19], arm: left, duration_s: 0.9}
    - {at: 174.9, lower_arm: left, duration_s: 0.9}
    - {at: 177.1, reach: [0.89, 0.46, 0.16], arm: right, duration_s: 0.68}
    - {at: 179.3, lower_arm: right, duration_s: 0.68}
    - {at: 182.0, reach: [0.85, 0.56, 0.03], arm: right, duration_s: 0.63}
    - {at: 184.9, lower_arm: right, duration_s: 0.63}
    - {at: 187.4, reach: [0.92, 0.39, 0.01], arm: right, duration_s: 0.89}
    - {at: 190.6, lower_arm: right, duration_s: 0.89}
    - {at: 192.7, reach: [0.93, 0.45, 0.11], arm: left, duration_s: 0.81}
    - {at: 195.4, lower_arm: left, duration_s: 0.81}
    - {at: 198.6, reach: [1.00, 0.62, 0.04], arm: left, duration_s: 1.12}
    - {at: 201.8, lower_arm: left, duration_s: 1.12}
    - {at: 205.4, reach: [0.97, 0.73, 0.15], arm: right, duration_s: 1.09}
    - {at: 208.6, lower_arm: right, duration_s: 1.09}
    - {at: 212.5, reach: [0.79, 0.07, 0.10], arm: left, duration_s: 0.78}
    - {at: 215.9, lower_arm: left, duration_s: 0.78}
    - {at: 218.8, reach: [0.96, 0.73, 0.13], arm: left, duration_s: 0.88}
    - {at: 222.2, lower_arm: left, duration_s: 0.88}
    - {at: 224.3, reach: [0.87, 0.36, 0.16], arm: right, duration_s: 0.91}
    - {at: 226.3, lower_arm: right, duration_s: 0.91}
    - {at: 228.5, reach: [0.94, 0.74, 0.00], arm: right, duration_s: 0.93}
    - {at: 231.8, lower_arm: right, duration_s: 0.93}
    - {at: 233.6, reach: [0.97, 0.68, 0.17], arm: left, duration_s: 1.2}
    - {at: 236.6, lower_arm: left, duration_s: 1.2}
    - {at: 239.0, reach: [1.00, 0.78, 0.12], arm: right, duration_s: 0.97}
    - {at: 242.3, lower_arm: right, duration_s: 0.97}
    - {at: 243.8, reach: [0.75, 0.33, 0.10], arm: right, duration_s: 1.12}
    - {at: 246.3, lower_arm: right, duration_s: 1.12}
    - {at: 248.9, reach: [0.95, 0.36, 0.19], arm: right, duration_s: 1.12}
    - {at: 252.9, lower_arm: right, duration_s: 1.12}
    - {at: 257.0, reach: [0.60, 0.18, 0.10], arm: right, duration_s: 0.67}
    - {at: 259.9, lower_arm: right, duration_s: 0.67}
    - {at: 263.4, reach: [1.02, 0.67, 0.11], arm: right, duration_s: 0.66}
    - {at: 266.4, lower_arm: right, duration_s: 0.66}
    - {at: 267.6, reach: [1.01, 0.67, 0.00], arm: left, duration_s: 1.05}
    - {at: 270.3, lower_arm: left, duration_s: 1.05}
    - {at: 272.0, reach: [1.00, 0.68, 0.00], arm: left, duration_s: 0.94}
    - {at: 274.3, lower_arm: left, duration_s: 0.94}
    - {at: 276.7, reach: [0.94, 0.60, 0.20], arm: right, duration_s: 0.69}
    - {at: 279.3, lower_arm: right, duration_s: 0.69}
    - {at: 280.9, reach: [0.98, 0.66, 0.11], arm: left, duration_s: 1.0}
    - {at: 283.9, lower_arm: left, duration_s: 1.0}
    - {at: 286.2, reach: [0.94, 0.43, 0.09], arm: right, duration_s: 0.71}
    - {at: 288.7, lower_arm: right, duration_s: 0.71}
    - {at: 291.8, reach: [1.03, 0.36, 0.14], arm: right, duration_s: 1.05}
    - {at: 294.0, lower_arm: right, duration_s: 1.05}
    - {at: 295.9, reach: [0.94, 0.62, 0.02], arm: left, duration_s: 1.13}
    - {at: 299.1, lower_arm: left, duration_s: 1.13}
    - {at: 302.1, reach: [1.02, 0.38, 0.18], arm: left, duration_s: 0.83}
    - {at: 303.9, lower_arm: left, duration_s: 0.83}
    - {at: 307.2, reach: [0.95, 0.41, 0.19], arm: right, duration_s: 0.94}
    - {at: 311.0, lower_arm: right, duration_s: 0.94}
    - {at: 312.5, reach: [0.97, 0.42, 0.14], arm: left, duration_s: 0.9}
    - {at: 314.9, lower_arm: left, duration_s: 0.9}
    - {at: 316.9, reach: [1.04, 0.76, 0.14], arm: right, duration_s: 0.77}
    - {at: 319.3, lower_arm: right, duration_s: 0.77}
    - {at: 322.3, reach: [0.88, 0.49, 0.08], arm: right, duration_s: 0.65}
    - {at: 324.6, lower_arm: right, duration_s: 0.65}
    - {at: 327.0, reach: [0.89, 0.35, 0.07], arm: right, duration_s: 1.18}
    - {at: 329.9, lower_arm: right, duration_s: 1.18}
    - {at: 333.8, reach: [0.89, 0.39, 0.03], arm: right, duration_s: 0.9}
    - {at: 337.6, lower_arm: right, duration_s: 0.9}
    - {at: 341.3, reach: [0.96, 0.75, 0.10], arm: right, duration_s: 1.03}
    - {at: 344.1, lower_arm: right, duration_s: 1.03}
    - {at: 346.9, reach: [0.89, 0.69, 0.11], arm: right, duration_s: 1.17}
    - {at: 350.3, lower_arm: right, duration_s: 1.17}
    - {at: 352.3, reach: [0.86, 0.43, 0.18], arm: left, duration_s: 0.82}
    - {at: 355.3, lower_arm: left, duration_s: 0.82}
    - {at: 356.6, reach: [0.95, 0.72, 0.01], arm: left, duration_s: 1.17}
    - {at: 358.8, lower_arm: left, duration_s: 1.17}
    - {at: 361.7, reach: [0.95, 0.54, 0.08], arm: left, duration_s: 0.88}
    - {at: 364.6, lower_arm: left, duration_s: 0.88}
    - {at: 368.3, reach: [0.91, 0.74, 0.02], arm: right, duration_s: 0.72}
    - {at: 372.0, lower_arm: right, duration_s: 0.72}
    - {at: 375.2, reach: [0.92, 0.40, 0.08], arm: left, duration_s: 0.97}
    - {at: 377.2, lower_arm: left, duration_s: 0.97}
    - {at: 379.9, reach: [0.88, 0.79, 0.04], arm: left, duration_s: 0.86}
    - {at: 381.8, lower_arm: left, duration_s: 0.86}
    - {at: 384.9, reach: [0.91, 0.73, 0.07], arm: left, duration_s: 0.91}
    - {at: 388.1, lower_arm: left, duration_s: 0.91}

# ssm.stop_delay_s follows the simulated arm; the guards keep 4 cm beyond S_p
# for the next frame's noise, as in machine_tending.yaml.
ssm: {guard_margin_m: 0.04}
