#!/usr/bin/env python3
"""A run stepped by hand and plotted as it goes, in notebook cells (`# %%`:
Jupyter, VS Code and Spyder run them one by one; as a script it runs them all
and writes the last frame and a frame every --every seconds of simulated time).

    PYTHONPATH=build/python python3 examples/python/step_and_plot.py --out step_out
"""
# %% The scenario and the figure
import argparse
import os
from typing import Dict, List

import matplotlib

if __name__ == "__main__" and "MPLBACKEND" not in os.environ:
    matplotlib.use("Agg")  # a script writes files; a notebook keeps its own backend
import matplotlib.pyplot as plt

import dangerfield as df

parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
parser.add_argument("--scenario", default=os.path.join(df.data_dir(), "scenarios", "machine_tending.yaml"))
parser.add_argument("--controller", default="", help="another controller than the scenario's")
parser.add_argument("--seconds", type=float, default=60.0, help="at most this long (s of simulated time)")
parser.add_argument("--every", type=float, default=5.0, help="a frame every this many s")
parser.add_argument("--out", default="step_out")
args, _kernel_args = parser.parse_known_args()  # a notebook's kernel passes its own arguments
os.makedirs(args.out, exist_ok=True)

sim = df.Simulation(args.scenario, controller=args.controller, log=False)
columns = ["t", "df", "clearance", "separation", "tool_speed", "speed_scale", "tool_x", "tool_y"]
trace: Dict[str, List[float]] = {c: [] for c in columns}
states: List[str] = []

fig = plt.figure(figsize=(12, 7))
grid = fig.add_gridspec(3, 2, width_ratios=[2, 1])
ax_field = fig.add_subplot(grid[0, 0])
ax_dist = fig.add_subplot(grid[1, 0], sharex=ax_field)
ax_speed = fig.add_subplot(grid[2, 0], sharex=ax_field)
ax_top = fig.add_subplot(grid[:, 1])
fig.suptitle(os.path.basename(args.scenario))


def heads(bodies: List[df.Obstacle]) -> List[List[float]]:
    """The (x, y) of each body's head sphere (m, base frame)."""
    return [list(o.geometry["center"][:2]) for o in bodies if o.type == "sphere"]


def draw() -> None:
    """Redraws the three panels from the trace so far."""
    for ax in (ax_field, ax_dist, ax_speed):
        ax.clear()
    t = trace["t"]
    ax_field.plot(t, trace["df"], label="danger field DF")
    ax_field.set_ylabel("DF")
    ax_dist.plot(t, trace["clearance"], label="clearance (link to person)")
    ax_dist.plot(t, trace["separation"], label="separation S")
    ax_dist.set_ylabel("m")
    ax_speed.plot(t, trace["tool_speed"], label="tool speed (m/s)")
    ax_speed.plot(t, trace["speed_scale"], label="speed scale")
    ax_speed.set_xlabel("t (s)")
    for ax in (ax_field, ax_dist, ax_speed):
        ax.legend(loc="upper right", fontsize="small")
    ax_field.set_title(f"t = {sim.t:.2f} s, {sim.state}, {sim.people_tracked} tracked")
    # Seen from above: the tool's path so far, where the people are and where they are seen.
    ax_top.clear()
    ax_top.plot(trace["tool_x"], trace["tool_y"], lw=0.8, label="tool")
    true_heads = heads(sim.people)
    seen_heads = heads([o for _, body in sim.tracked for o in body])
    if true_heads:
        ax_top.scatter(*zip(*true_heads), marker="o", label="person (truth)")
    if seen_heads:
        ax_top.scatter(*zip(*seen_heads), marker="x", label="person (tracked)")
    ax_top.scatter([0.0], [0.0], marker="s", color="k", label="robot base")
    ax_top.set_aspect("equal", adjustable="datalim")
    ax_top.set_xlabel("x (m)")
    ax_top.set_ylabel("y (m)")
    ax_top.legend(loc="upper right", fontsize="small")


# %% Step it: 0.1 s at a time, the figure redrawn every --every seconds
steps_per_sample = 25
next_frame = args.every
while not sim.finished and sim.t < args.seconds:
    sim.step(steps_per_sample)
    record = sim.record
    for c in columns:
        trace[c].append(float(record[c]))
    states.append(sim.state)
    if sim.t >= next_frame:
        draw()
        fig.savefig(os.path.join(args.out, f"frame_{next_frame:06.2f}s.png"))
        next_frame += args.every

# %% The end: the last frame and the summary
draw()
fig.savefig(os.path.join(args.out, "step.png"))
summary, _ = sim.finish(baseline=False)
print(f"{sim.steps} steps ({sim.t:.2f} s): {summary['cycles_completed']} cycles, "
      f"least clearance {min(trace['clearance']):.3f} m, states seen {sorted(set(states))}; "
      f"figures in {args.out}/")
