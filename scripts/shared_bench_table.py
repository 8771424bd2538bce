#!/usr/bin/env python3
"""ssm against danger_field+ssm on the shared bench over several of the
person's timelines (docs/generator.md, "A shared bench"):

    scripts/shared_bench_table.py --cli build-release/apps/dangerfield --seeds 1 2 3 4 5 6

Seed k makes the person's timeline (scripts/shared_bench_timeline.py --seed k)
and the tracker's noise (the scenario's seed). Prints a Markdown table."""
import argparse
import json
import os
import subprocess
import sys
import tempfile

HERE = os.path.dirname(os.path.abspath(__file__))
sys.path.insert(0, HERE)
from shared_bench_timeline import timeline  # noqa: E402

SCENARIO = os.path.join(HERE, "..", "scenarios", "shared_bench.yaml")


def variant(text, seed):
    head = text[: text.index("  timeline:\n") + len("  timeline:\n")]
    tail = text[text.index("\n# ssm.stop_delay_s"):]
    head = head.replace("\nseed: 35\n", "\nseed: %d\n" % seed)
    return head + "\n".join(timeline(seed, 390.0)) + "\n" + tail


def run(cli, path, controller, out):
    subprocess.run([cli, "sim", path, "--controller", controller, "--out", out, "--no-replay",
                    "--no-figures", "--no-baseline", "--log-every", "100"],
                   check=True, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    with open(os.path.join(out, "summary.json")) as f:
        return json.load(f)


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--cli", required=True, help="the dangerfield executable")
    ap.add_argument("--seeds", type=int, nargs="+", default=[1, 2, 3, 4, 5, 6])
    a = ap.parse_args()
    text = open(SCENARIO).read()
    print("| seed | ssm done at (s) | danger_field+ssm done at (s) | throughput | "
          "true contacts moving | true S < S_p within the assumptions (s) |")
    print("|---:|---:|---:|---:|---:|---:|")
    gains = []
    with tempfile.TemporaryDirectory() as tmp:
        # The scenario's cell file is relative to it: the variants sit beside it.
        for k in a.seeds:
            path = os.path.join(os.path.dirname(SCENARIO), ".shared_bench_seed%d.yaml" % k)
            with open(path, "w") as f:
                f.write(variant(text, k))
            try:
                s = run(a.cli, path, "ssm", os.path.join(tmp, "ssm%d" % k))
                d = run(a.cli, path, "danger_field+ssm", os.path.join(tmp, "df%d" % k))
            finally:
                os.remove(path)
            if not (s["task_done"] and d["task_done"]):
                print("| %d | task not done |" % k)
                continue
            g = s["task_done_at_s"] / d["task_done_at_s"] - 1.0
            gains.append(g)
            why = lambda x: x["true_ssm_violation_by_reason_s"]["within_assumptions"]
            print("| %d | %.1f | %.1f | %+.1f %% | %d / %d | %.3f / %.3f |" % (
                k, s["task_done_at_s"], d["task_done_at_s"], 100 * g, s["true_contacts_moving"],
                d["true_contacts_moving"], why(s), why(d)))
    if gains:
        print("\nmean throughput gain of danger_field+ssm over ssm: %+.1f %% over %d timelines"
              % (100 * sum(gains) / len(gains), len(gains)))


if __name__ == "__main__":
    main()
