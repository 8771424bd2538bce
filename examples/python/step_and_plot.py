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
columns = ["t", "df", "clearance", "separation", "tool_speed", "speed_scale"]
trace: Dict[str, List[float]] = {c: [] for c in columns}
states: List[str] = []

fig, (ax_field, ax_dist, ax_speed) = plt.subplots(3, 1, sharex=True, figsize=(8, 7))
fig.suptitle(os.path.basename(args.scenario))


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
