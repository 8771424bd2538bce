# The fixed obstacles of the shared bench (base frame: the iiwa stands on the
# 0.1 m mounting plate on the bench, z = 0 at its top; the bench top is at
# z = -0.1 and the floor 1.0 m below). They deflect the arm (the
# evasive term) but do not count in the DF the supervisor compares with
# df_sup (docs/generator.md).
static_obstacles:
  # The bench top, 1.4 m deep (x from -0.3 to 1.1) and 2.4 m long.
  - {name: bench_top, type: box, center: [0.4, 0.0, -0.125], size: [1.4, 2.4, 0.05]}
  # The fixtures the part is picked from and placed on: 6 cm below the flange at pick and place.
  - {name: pick_fixture, type: box, center: [0.276, -0.477, -0.005], size: [0.16, 0.16, 0.19], rpy_deg: [0, 0, -60]}
  - {name: place_fixture, type: box, center: [0.276, 0.477, -0.005], size: [0.16, 0.16, 0.19], rpy_deg: [0, 0, 60]}
