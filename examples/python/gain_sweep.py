#!/usr/bin/env python3
"""A sweep of the brake gain beta on the machine-tending scenario: cycle time
against the least clearance to the person, one simulated run per value
(in threads: the simulator releases the GIL).

    PYTHONPATH=build/python python3 examples/python/gain_sweep.py --out out
"""
import argparse
import concurrent.futures
import copy
import os

import yaml

import dangerfield as df


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--scenario", default=os.path.join(df.data_dir(), "scenarios", "machine_tending.yaml"))
    parser.add_argument("--out", default="sweep_out")
    parser.add_argument("--betas", default="0,1,2,3,5,8", help="comma-separated values of beta")
    parser.add_argument("--jobs", type=int, default=os.cpu_count() or 1)
    args = parser.parse_args()

    base = yaml.safe_load(open(args.scenario))
    betas = [float(b) for b in args.betas.split(",")]

    def run(beta):
        scenario = copy.deepcopy(base)
        scenario.setdefault("generator", {})["beta"] = beta
        summary, _ = df.run_scenario(scenario, base_dir=os.path.dirname(os.path.abspath(args.scenario)),
                                     log=False)
        return summary

    with concurrent.futures.ThreadPoolExecutor(args.jobs) as pool:
        summaries = list(pool.map(run, betas))

    print(f"{'beta':>5} {'cycle (s)':>9} {'loss (s)':>8} {'clearance (m)':>13} {'max DF':>7} {'done':>5}")
    for beta, s in zip(betas, summaries):
        loss = s["cycle_time_loss_s"]
        print(f"{beta:5.1f} {s['cycle_time_mean_s']:9.2f} {loss if loss is not None else float('nan'):8.2f} "
              f"{s['min_clearance_m'] or float('inf'):13.3f} {s['max_df']:7.2f} {str(s['task_done']):>5}")

    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(6, 4.2), constrained_layout=True)
    x = [s["min_clearance_m"] for s in summaries]
    y = [s["cycle_time_mean_s"] for s in summaries]
    ax.plot(x, y, "o-")
    for beta, xi, yi in zip(betas, x, y):
        ax.annotate(f"β = {beta:g}", (xi, yi), textcoords="offset points", xytext=(5, 5))
    ax.set_xlabel("least clearance to the person (m)")
    ax.set_ylabel("mean task cycle (s)")
    ax.set_title(f"{base['name']}: the brake gain beta")
    os.makedirs(args.out, exist_ok=True)
    path = os.path.join(args.out, "gain_sweep.png")
    fig.savefig(path, dpi=110)
    print(f"wrote {path}")


if __name__ == "__main__":
    main()
