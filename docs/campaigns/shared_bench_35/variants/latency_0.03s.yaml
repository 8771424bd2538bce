# A variant of campaigns/shared_bench.yaml: its first 100 episodes under
# danger_field+ssm and ssm with every tracker at 0.03 s of latency (a uniform
# draw of width 1e-6, so that every other draw, and so every person, is the
# same as in the campaign). Paired with its lines by scripts/paired_lines.py:
#   dangerfield campaign docs/campaigns/shared_bench_35/variants/latency_0.03s.yaml --out latency_0.03s
name: shared_bench
scenario: ../../../../scenarios/shared_bench.yaml   # the bench, the iiwa, its task; its person is replaced
controllers: [danger_field+ssm, ssm]
episodes: 100
seed: 3535
duration_s: 400          # at most; an episode ends when its task is done
entry_distance_m: 3.5    # people start this far from the base, on their side
places:                  # their own work on the bench (x, y, m); they stand stop_distance_m in front
  bench_left: [1.0, 0.6]     # beside the place fixture
  bench_right: [1.0, -0.6]   # beside the pick fixture
people:
  count: {choice: [1, 2], weights: [3, 1]}
  entry: {choice: [east]}                  # the bench's front
  entry_offset_m: {uniform: [-1.5, 1.5]}
  heading_deg: {uniform: [-20, 20]}
  speed_mps: {uniform: [0.5, 1.5]}
  goal: {choice: [bench_left, bench_right]}
  stop_distance_m: {uniform: [0.3, 0.45]}  # standing at the bench's edge
  reach: {choice: [left, right]}           # the hand that reaches first
  reach_height_m: {uniform: [0.92, 1.25]}  # above the floor: the bench top is at 0.9 m
  stay_s: {uniform: [60, 300]}             # most of the episode
  visits: 1
  arrival_phase: {uniform: [0, 0.5]}
  height_m: {normal: [1.75, 0.08], min: 1.5, max: 2.0}
  # Their work while they stay.
  reach_per_min: {uniform: [4, 20]}
  reach_spread_m: {uniform: [0.05, 0.2]}
  shared_share: {uniform: [0, 0.4]}
  shared_depth_m: {uniform: [0.1, 0.4]}
  reach_hold_s: {uniform: [0.5, 4]}
tracker:
  rate_hz: {uniform: [15, 30]}
  latency_s: {uniform: [0.03, 0.030001]}  # 0.03 s: the same draws, so the same people
  noise_m: {uniform: [0, 0.02]}
  dropout: {uniform: [0, 0.02]}
  low_confidence: {uniform: [0, 0.003]}
  loss_per_min: {uniform: [0, 0.5]}
  loss_s: {uniform: [0.1, 1.0]}
  layout: {choice: [nite15, azure_kinect32]}
