"""Figures of a `dangerfield sim` run: danger_field.png (the paper's Fig. 9),
clearance.png, separation.png, joints.png and speed.png, from DIR/log.csv and DIR/summary.json.

Usage: /usr/bin/python3 scripts/plot_sim.py DIR
"""
import csv
import json
import math
import sys

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402


# At most this many points per curve: a long run's log is read a row at a
# time and reduced to buckets (the first row of each, with the bucket's
# highest DF and lowest clearance), so memory does not grow with the run.
MAX_POINTS = 100_000


def count_rows(path):
    rows = 0
    with open(path, "rb") as f:
        while chunk := f.read(1 << 20):
            rows += chunk.count(b"\n")
    return max(0, rows - 1)


def load(out_dir):
    path = f"{out_dir}/log.csv"
    bucket = max(1, -(-count_rows(path) // MAX_POINTS))
    with open(path, newline="") as f:
        reader = csv.reader(f)
        header = next(reader)
        cols = {k: [] for k in header}
        i_df, i_c = header.index("df"), header.index("clearance")
        # S, S_p and the margin of the bucket's row with the least margin (logs
        # before speed and separation monitoring have none).
        ssm = [header.index(k) for k in ("separation", "ssm_required", "ssm_margin")
               if k in header]
        rows = []  # the bucket being read

        def margin(r):
            m = float(r[ssm[2]])
            return m if math.isfinite(m) else math.inf

        def flush():
            first = rows[0]
            first[i_df] = repr(max(float(r[i_df]) for r in rows))
            first[i_c] = repr(min(float(r[i_c]) for r in rows))
            if len(ssm) == 3:
                worst = min(rows, key=margin)
                for i in ssm:
                    first[i] = worst[i]
            for k, x in zip(header, first):
                cols[k].append(x)
            rows.clear()

        for row in reader:
            rows.append(row)
            if len(rows) == bucket:
                flush()
        if rows:
            flush()
    with open(f"{out_dir}/summary.json") as f:
        summary = json.load(f)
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

    if "separation" in d:
        fig, ax = plt.subplots(figsize=(9, 3.5))
        bands(ax, t, s)
        sep = [x if math.isfinite(x) else float("nan") for x in d["separation"]]
        req = [x if math.isfinite(x) else float("nan") for x in d["ssm_required"]]
        ax.plot(t, sep, lw=1.0, label="S: reference to tracked person")
        ax.plot(t, req, lw=1.0, color="C3",
                label="S$_p$ (ISO/TS 15066) of the pair with the least margin")
        ax.set_xlabel("t (s)")
        ax.set_ylabel("distance (m)")
        ax.set_title(f"{s.get('controller', 'danger_field')}: separation and the protective "
                     f"separation distance ({s.get('ssm_violation_s', 0):.2f} s below it moving)")
        top = max([x for x in sep + req if math.isfinite(x)], default=1.0)
        ax.set_ylim(0.0, min(top, 3.0) * 1.05)
        ax.legend(loc="upper right")
        fig.tight_layout()
        fig.savefig(f"{out_dir}/separation.png", dpi=120)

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
