# A variant of campaigns/machine_tending.yaml: its first 2000 episodes under danger_field,
# made after the kinetic brake's step was capped (docs/generator.md, "Its step
# is capped"; the campaign's lines were made before). The same file, seed and
# draws, so the same people. Paired with the campaign's lines by
# scripts/paired_lines.py:
#   dangerfield campaign docs/campaigns/machine_tending_34/variants/brake_capped.yaml --out brake_capped
name: machine_tending
scenario: ../../../../scenarios/machine_tending.yaml   # the cell, robot, task; its person is replaced
controllers: [danger_field]
episodes: 2000
seed: 2026
duration_s: 240          # at most; an episode ends when its task is done
entry_distance_m: 3.5    # people start this far from the base, on their side
places:                  # where people go (x, y on the floor, m)
  pick: [0.31, -0.54]    # the storage station
  place: [0.23, 0.62]    # the machine's loading table
  machine: [0.31, 0.85]  # the machine's door
people:
  count: {choice: [1, 2, 3]}
  entry: {choice: [south, east, north]}
  entry_offset_m: {uniform: [-1.5, 1.5]}
  heading_deg: {uniform: [-45, 45]}
  speed_mps: {uniform: [0.5, 2.0]}
  goal: {choice: [pick, place, machine, across, random], weights: [3, 3, 2, 1, 1]}
  goal_angle_deg: {uniform: [-120, 120]}
  goal_radius_m: {uniform: [0.5, 2.0]}
  stop_distance_m: {uniform: [0.3, 1.5]}
  reach: {choice: [none, left, right], weights: [2, 1, 1]}
  reach_height_m: {uniform: [0.6, 1.4]}
  stay_s: {uniform: [1, 12]}
  visits: {choice: [1, 2, 3]}
  arrival_phase: {uniform: [0, 1]}
  height_m: {normal: [1.75, 0.08], min: 1.5, max: 2.0}
tracker:
  rate_hz: {uniform: [15, 30]}
  latency_s: {uniform: [0.03, 0.25]}
  noise_m: {uniform: [0, 0.02]}
  dropout: {uniform: [0, 0.02]}            # frames lost one by one
  low_confidence: {uniform: [0, 0.003]}    # per joint and frame
  loss_per_min: {uniform: [0, 0.5]}        # periods of loss (occlusions): Poisson starts
  loss_s: {uniform: [0.1, 1.0]}            # and how long each lasts
  layout: {choice: [nite15, azure_kinect32]}  # NiTE (hands) or Azure Kinect (forearms end at the wrist)
