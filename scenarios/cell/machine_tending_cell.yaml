# The fixed obstacles of the machine-tending cell (base frame; the robot
# stands on the floor, z = 0), shared by machine_tending.yaml and
# no_person.yaml. They deflect the arm (the evasive term) but do not count in
# the DF the supervisor compares with df_sup (docs/generator.md).
static_obstacles:
  # The storage station the workpiece is picked from: 6 cm below the wrist at `pick`.
  - {name: storage_station, type: box, center: [0.310, -0.537, 0.135], size: [0.40, 0.50, 0.27], rpy_deg: [0, 0, -60]}
  # The machine's loading table at `place`, and the machine behind it
  # (machine.obj, 108 triangles: scripts/make_machine_mesh.py).
  - {name: loading_table, type: box, center: [0.226, 0.620, 0.135], size: [0.45, 0.50, 0.27], rpy_deg: [0, 0, 70]}
  - {name: machine, type: mesh, file: machine.obj, position: [0.308, 0.846, 0.0], rpy_deg: [0, 0, 70]}
