#!/usr/bin/python3
"""Pictures of the danger field from `dangerfield field` (paper Fig. 1).

Usage: plot_field.py FIELD_SLICES.json OUT_DIR
Writes OUT_DIR/field_yz.png, field_xz.png, field_xy.png: the total field DF on
three planes through a point, log colour scale, with the robot's links and the
velocities of their end points drawn. Needs matplotlib (python3-matplotlib).
"""
import json
import sys

import matplotlib

matplotlib.use("Agg")
import matplotlib.colors as colors  # noqa: E402
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

AXES = "xyz"


def main():
    data = json.load(open(sys.argv[1]))
    out_dir = sys.argv[2]
    for s in data["slices"]:
        df = np.array(s["df"], dtype=float)
        u, v = s["u_axis"], s["v_axis"]
        fig, ax = plt.subplots(figsize=(7, 6))
        positive = df[df > 0]
        vmin = max(positive.min(), positive.max() * 1e-3) if positive.size else 1e-3
        im = ax.imshow(df, origin="lower", extent=[*s["u_range"], *s["v_range"]], cmap="inferno",
                       norm=colors.LogNorm(vmin=vmin, vmax=max(df.max(), vmin * 10)), aspect="equal")
        ax.contour(np.linspace(*s["u_range"], df.shape[1]), np.linspace(*s["v_range"], df.shape[0]), df,
                   levels=np.geomspace(vmin, df.max(), 8), colors="white", linewidths=0.4, alpha=0.6)
        for link in data["links"]:
            a, b = link["a"], link["b"]
            ax.plot([a[u], b[u]], [a[v], b[v]], color="cyan", linewidth=3, solid_capstyle="round")
            for p, vel in ((a, link["va"]), (b, link["vb"])):
                if abs(vel[u]) + abs(vel[v]) > 1e-9:
                    ax.quiver(p[u], p[v], vel[u], vel[v], color="lime", angles="xy", scale_units="xy", scale=4,
                              width=0.004)
        ax.set_xlabel(f"{AXES[u]} (m)")
        ax.set_ylabel(f"{AXES[v]} (m)")
        ax.set_title(f"{data['robot']}: danger field DF on the {s['name']} plane, "
                     f"{AXES[s['normal_axis']]} = {s['offset']:.3f} m")
        fig.colorbar(im, ax=ax, label="DF (SDF + DDF)")
        fig.tight_layout()
        fig.savefig(f"{out_dir}/field_{s['name']}.png", dpi=110)
        plt.close(fig)


if __name__ == "__main__":
    main()
