#!/usr/bin/env python3
"""The person's timeline of scenarios/shared_bench.yaml: they walk to the
bench's front and work there for the whole run. Every 2-8 s one hand reaches
to a point of their own part of the bench (4 in 5) or of the shared area in
front of the arm (1 in 5), holds it 1-3 s and comes back.

    scripts/shared_bench_timeline.py --seed 35 --until 390 > timeline.yaml

prints the `timeline:` entries (indented for the scenario's person:)."""
import argparse
import random

OWN = ((0.85, 1.05), (0.35, 0.80), (0.00, 0.20))     # x, y, z ranges (m, base frame)
SHARED = ((0.55, 0.80), (-0.05, 0.40), (0.05, 0.30))


def timeline(seed, until, stand=(1.30, 0.55)):
    r = random.Random(seed)
    ev = ["    - {at: 1, walk_to: [%.2f, %.2f], speed: 1.0, face_deg: 180}" % stand]
    t = 5.0
    while t < until:
        arm = "right" if r.random() < 0.5 else "left"
        box = SHARED if r.random() < 0.2 else OWN
        p = tuple(r.uniform(*span) for span in box)
        move = round(r.uniform(0.6, 1.2), 2)
        hold = r.uniform(1.0, 3.0)
        ev.append("    - {at: %.1f, reach: [%.2f, %.2f, %.2f], arm: %s, duration_s: %s}"
                  % (t, *p, arm, move))
        t_lower = t + move + hold
        ev.append("    - {at: %.1f, lower_arm: %s, duration_s: %s}" % (t_lower, arm, move))
        t = t_lower + move + r.uniform(0.5, 3.0)
    return ev


if __name__ == "__main__":
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--seed", type=int, default=35)
    ap.add_argument("--until", type=float, default=390.0, help="the last reach starts before this (s)")
    a = ap.parse_args()
    print("\n".join(timeline(a.seed, a.until)))
