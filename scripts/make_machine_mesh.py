#!/usr/bin/env python3
"""Writes scenarios/cell/machine.obj: the housing of a machine tool, 0.6 m
deep, 0.9 m wide, 1.4 m tall, 2 cm sheet walls, a loading door 0.6 m wide
and 0.6 m tall (0.3 m up) in the front wall, a fixture table inside.

Frame: the origin at the bottom of the front wall's middle, x into the
machine (away from the robot), y along the front, z up; metres. Every wall
is a closed box of 12 triangles, wound outwards.

    python3 scripts/make_machine_mesh.py scenarios/cell/machine.obj
"""
import sys

DEPTH, WIDTH, HEIGHT, WALL = 0.6, 0.9, 1.4, 0.02
DOOR_HALF_WIDTH, DOOR_BOTTOM, DOOR_TOP = 0.3, 0.3, 0.9

# (x0, x1, y0, y1, z0, z1) of each solid part.
w = WIDTH / 2
parts = [
    (DEPTH - WALL, DEPTH, -w, w, 0.0, HEIGHT),          # back wall
    (0.0, DEPTH, -w, -w + WALL, 0.0, HEIGHT),           # side walls
    (0.0, DEPTH, w - WALL, w, 0.0, HEIGHT),
    (0.0, DEPTH, -w, w, HEIGHT - WALL, HEIGHT),         # roof
    (0.0, WALL, -w, -DOOR_HALF_WIDTH, 0.0, HEIGHT),     # front wall around the door
    (0.0, WALL, DOOR_HALF_WIDTH, w, 0.0, HEIGHT),
    (0.0, WALL, -DOOR_HALF_WIDTH, DOOR_HALF_WIDTH, 0.0, DOOR_BOTTOM),
    (0.0, WALL, -DOOR_HALF_WIDTH, DOOR_HALF_WIDTH, DOOR_TOP, HEIGHT),
    (0.2, 0.45, -0.2, 0.2, 0.0, 0.35),                  # fixture table inside
]

# Corner k of a box has bits (x: 1, y: 2, z: 4); faces as outward quads.
FACES = [(0, 4, 6, 2), (1, 3, 7, 5), (0, 1, 5, 4), (2, 6, 7, 3), (0, 2, 3, 1), (4, 5, 7, 6)]


def main(path):
    lines = ["# machine tool housing for scenarios/machine_tending.yaml",
             "# written by scripts/make_machine_mesh.py; metres"]
    base = 1
    for x0, x1, y0, y1, z0, z1 in parts:
        for k in range(8):
            x = x1 if k & 1 else x0
            y = y1 if k & 2 else y0
            z = z1 if k & 4 else z0
            lines.append(f"v {x:.4f} {y:.4f} {z:.4f}")
        for a, b, c, d in FACES:
            lines.append(f"f {base + a} {base + b} {base + c}")
            lines.append(f"f {base + a} {base + c} {base + d}")
        base += 8
    with open(path, "w") as f:
        f.write("\n".join(lines) + "\n")


if __name__ == "__main__":
    main(sys.argv[1] if len(sys.argv) > 1 else "scenarios/cell/machine.obj")
