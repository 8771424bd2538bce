#!/usr/bin/env python3
"""The danger field around the paper's person (examples/eval_person.json).

Draws the robot's static field (SDF) and kinetic field (DDF) on the vertical
plane through the person, the person's primitives on it, and prints the
field the person gets with its per-link breakdown.

    PYTHONPATH=build/python python3 examples/python/field_around_person.py --out out
"""
import argparse
import json
import os

import numpy as np

import dangerfield as df



def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--query", default=os.path.join(os.path.dirname(os.path.abspath(__file__)),
                                                        "..", "eval_person.json"))
    parser.add_argument("--out", default="field_out")
    parser.add_argument("--cells", type=int, default=120, help="grid cells per side")
    args = parser.parse_args()

    query = json.load(open(args.query))
    robot = df.load_robot(query["robot"])
    q, qd = np.array(query["q"]), np.array(query["qd"])
    person = [df.obstacle(o) for o in query["obstacles"]]
    field = df.DangerField(robot, query.get("params"), max_obstacles=len(person))

    # What the person gets, and from which links.
    r = field.evaluate(q, qd, person)
    print(f"person: SDF {r.sdf:.4f}, DDF {r.ddf:.4f}, DF {r.df:.4f}, "
          f"least clearance {r.min_clearance:.3f} m")
    pairs = r.pairs
    for link in robot.link_names:
        mine = pairs["link_name"] == np.array(link) if len(pairs["sdf"]) else []
        share = pairs["sdf"][mine].sum() + pairs["ddf"][mine].sum()
        print(f"  {link:10s} {share:9.4f}  ({100 * share / r.df:4.1f} %)")

    # The robot's field on the plane y = the person's mean y.
    points = np.array([p for o in query["obstacles"] for k, p in o.items() if k in ("a", "b", "c", "center", "p")])
    y = points[:, 1].mean()
    xs = np.linspace(-0.2, 1.2, args.cells)
    zs = np.linspace(0.0, 1.8, args.cells)
    gx, gz = np.meshgrid(xs, zs)
    grid = np.column_stack([gx.ravel(), np.full(gx.size, y), gz.ravel()])
    sdf, ddf = field.field_at(q, qd, grid)

    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    from matplotlib.colors import LogNorm

    fig, axes = plt.subplots(1, 2, figsize=(11, 4.8), constrained_layout=True)
    segs = robot.link_segments(q)
    for ax, values, title in ((axes[0], sdf, "static field SDF"), (axes[1], ddf, "kinetic field DDF")):
        v = np.maximum(values.reshape(gx.shape), 1e-3)
        m = ax.pcolormesh(gx, gz, v, norm=LogNorm(vmin=max(v.min(), 1e-3), vmax=v.max()), shading="auto")
        fig.colorbar(m, ax=ax, shrink=0.85)
        for a, b in segs:
            ax.plot([a[0], b[0]], [a[2], b[2]], "w-", lw=3)
        for o in query["obstacles"]:
            if o["type"] == "sphere":
                ax.add_patch(plt.Circle((o["center"][0], o["center"][2]), o["radius"], fill=False, color="r"))
            else:
                corners = [o[k] for k in ("a", "b", "c") if k in o]
                corners.append(corners[0])
                ax.plot([c[0] for c in corners], [c[2] for c in corners], "r-", lw=2)
        ax.set_title(f"{title} at y = {y:.2f} m (person in red)")
        ax.set_xlabel("x (m)")
        ax.set_ylabel("z (m)")
        ax.set_aspect("equal")
    os.makedirs(args.out, exist_ok=True)
    path = os.path.join(args.out, "field_around_person.png")
    fig.savefig(path, dpi=110)
    print(f"wrote {path} ({args.cells}x{args.cells} points)")


if __name__ == "__main__":
    main()
