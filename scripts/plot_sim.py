"""Figures of a `dangerfield sim` run: danger_field.png (the paper's Fig. 9),
clearance.png, joints.png and speed.png, from DIR/log.csv and DIR/summary.json.

Usage: /usr/bin/python3 scripts/plot_sim.py DIR
"""
import csv
import json
import math
import sys

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402


def load(out_dir):
    with open(f"{out_dir}/log.csv", newline="") as f:
        rows = list(csv.DictReader(f))
    with open(f"{out_dir}/summary.json") as f:
        summary = json.load(f)
    cols = {k: [r[k] for r in rows] for k in rows[0]}
    num = {k: [float(x) for x in v] for k, v in cols.items() if k != "state"}
    return num, cols["state"], summary


def bands(ax, t, summary):
    end = t[-1] if t else 0.0
    for a, b in summary["suspensions"]:
        ax.axvspan(a, end if b is None else b, color="0.85", zorder=0)


def main(out_dir):
    d, state, s = load(out_dir)
    t = d["t"]

    fig, ax = plt.subplots(figsize=(9, 3.5))
    bands(ax, t, s)
    ax.plot(t, d["df"], lw=1.0, label="DF")
    ax.axhline(s["df_sup"], color="C3", ls="--", lw=1, label="DF$_{sup}$")
    ax.axhline(s["df_inf"], color="C2", ls="--", lw=1, label="DF$_{inf}$")
    ax.set_xlabel("t (s)")
    ax.set_ylabel("danger field")
    ax.set_title(f"{s['scenario']}: danger field (grey: task suspended)")
    ax.legend(loc="upper right")
    fig.tight_layout()
    fig.savefig(f"{out_dir}/danger_field.png", dpi=120)

    fig, ax = plt.subplots(figsize=(9, 3.5))
    bands(ax, t, s)
    c = [x if math.isfinite(x) else float("nan") for x in d["clearance"]]
    ax.plot(t, c, lw=1.0, label="arm to person (true)")
    ax.axhline(0.0, color="k", lw=0.8)
    ax.set_xlabel("t (s)")
    ax.set_ylabel("clearance (m)")
    ax.set_title("minimum clearance between the arm and the person")
    ax.legend(loc="upper right")
    fig.tight_layout()
    fig.savefig(f"{out_dir}/clearance.png", dpi=120)

    n = sum(1 for k in d if k.startswith("q_ref"))
    fig, axes = plt.subplots(2, 1, figsize=(9, 6), sharex=True)
    for k in range(1, n + 1):
        axes[0].plot(t, d[f"q{k}"], lw=1.0, label=f"q{k}")
        axes[1].plot(t, d[f"qd{k}"], lw=1.0, label=f"q̇{k}")
    for ax in axes:
        bands(ax, t, s)
    lim = s.get("joint_limits")
    if lim:
        for k, l in enumerate(lim):
            axes[0].axhline(l["lower"], color=f"C{k}", ls=":", lw=0.7)
            axes[0].axhline(l["upper"], color=f"C{k}", ls=":", lw=0.7)
            axes[1].axhline(l["velocity"], color=f"C{k}", ls=":", lw=0.7)
            axes[1].axhline(-l["velocity"], color=f"C{k}", ls=":", lw=0.7)
    axes[0].set_ylabel("q (rad)")
    axes[1].set_ylabel("q̇ (rad/s)")
    axes[1].set_xlabel("t (s)")
    axes[0].set_title("joints (dotted: limits)")
    axes[0].legend(loc="upper right", ncol=n, fontsize=7)
    fig.tight_layout()
    fig.savefig(f"{out_dir}/joints.png", dpi=120)

    fig, ax = plt.subplots(figsize=(9, 3.5))
    bands(ax, t, s)
    ax.plot(t, d["tool_speed"], lw=1.0)
    ax.set_xlabel("t (s)")
    ax.set_ylabel("tool speed (m/s)")
    ax.set_title("tool speed")
    fig.tight_layout()
    fig.savefig(f"{out_dir}/speed.png", dpi=120)


if __name__ == "__main__":
    main(sys.argv[1])
