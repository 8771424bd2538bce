#!/usr/bin/env python3
"""Runs shipped scenarios with every controller and prints the rows of the
tables of docs/ssm.md (markdown), from each run's summary.json: what the
controller saw, then SSM's truth (docs/ssm.md, "Ground truth").

  scripts/controller_table.py [--cli build/apps/dangerfield] [--jobs N] SCENARIO...

SCENARIO is a name under scenarios/ (machine_tending) or a path.
"""
import argparse
import concurrent.futures
import json
import os
import subprocess
import tempfile

CONTROLLERS = ["danger_field", "danger_field+ssm", "ssm", "zone_stop"]
ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))


def run(cli, scenario, controller, out):
    subprocess.run([cli, "sim", scenario, "--controller", controller, "--no-replay",
                    "--no-figures", "--out", out], check=True, stdout=subprocess.DEVNULL)
    with open(os.path.join(out, "summary.json")) as f:
        return json.load(f)


def m(v):
    return "–" if v is None else f"{v:.3f}"


def row(name, controller, s):
    done = f"{s['task_done_at_s']:.2f}" if s["task_done"] else "not done"
    cycles = ", ".join(f"{c:.2f}" for c in s["cycle_times_s"])
    loss = s["cycle_time_loss_s"]
    loss = "–" if loss is None else f"{loss:+.2f}"
    why = s["true_ssm_violation_by_reason_s"]
    truth = (f"{s['true_ssm_violation_s']:.2f} ({why['within_assumptions']:.2f} / "
             f"{why['faster_than_v_h']:.2f} / {why['unseen']:.2f})")
    return (f"| {name} | `{controller}` | {done} | {cycles} | {s['suspensions_total']} / "
            f"{s['protective_stops']} | {m(s['min_separation_m'])} | {m(s['min_clearance_m'])} | "
            f"{s['ssm_violation_s']:.2f}, {s['ssm_violations']} | "
            f"{s['ssm_violation_standstill_s']:.2f} | {truth} | {s['true_contacts_moving']} | "
            f"{loss} |")


def main():
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--cli", default=os.path.join(ROOT, "build", "apps", "dangerfield"))
    p.add_argument("--jobs", type=int, default=os.cpu_count() or 1)
    p.add_argument("scenarios", nargs="+")
    a = p.parse_args()
    paths = [s if s.endswith((".yaml", ".yml")) else os.path.join(ROOT, "scenarios", s + ".yaml")
             for s in a.scenarios]
    with tempfile.TemporaryDirectory() as tmp, \
            concurrent.futures.ThreadPoolExecutor(a.jobs) as pool:
        jobs = {(path, c): pool.submit(run, a.cli, path, c,
                                       os.path.join(tmp, f"{i}-{c}"))
                for i, path in enumerate(paths) for c in CONTROLLERS}
        for path in paths:
            name = os.path.splitext(os.path.basename(path))[0]
            for c in CONTROLLERS:
                print(row(name, c, jobs[(path, c)].result()), flush=True)


if __name__ == "__main__":
    main()
