#!/usr/bin/env python3
"""Pairs two campaigns of the same file and seed run on two variants of its
base scenario (so episode k has the same people in both), and gives one
controller's paired throughput of B against A with a 95 % confidence interval:

    scripts/paired_lines.py A/episodes.jsonl B/episodes.jsonl --controller danger_field+ssm

The episodes' draws depend only on the campaign's seed and the episode
(docs/campaigns.md), so a variant of the scenario's gains changes the runs,
not the people."""
import argparse
import json
import math


def load(path, controller):
    out = {}
    with open(path) as f:
        for line in f:
            j = json.loads(line)
            if j.get("controller") == controller and "error" not in j:
                out[j["episode"]] = j
    return out


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("a")
    ap.add_argument("b")
    ap.add_argument("--controller", default="danger_field+ssm")
    a = ap.parse_args()
    A, B = load(a.a, a.controller), load(a.b, a.controller)
    both = sorted(set(A) & set(B))
    rel = []
    for k in both:
        ta, tb = A[k]["throughput_cycles_per_h"], B[k]["throughput_cycles_per_h"]
        if ta > 0:
            rel.append(tb / ta - 1.0)
    if len(rel) < 2:
        raise SystemExit("fewer than 2 paired episodes with throughput in A")
    n = len(rel)
    mean = sum(rel) / n
    sd = math.sqrt(sum((r - mean) ** 2 for r in rel) / (n - 1))
    half = 1.96 * sd / math.sqrt(n)
    worse = lambda d, key: sum(1 for k in both if d[k].get(key, 0) > 0)
    print("%s: %d paired episodes; B against A: %+.2f %% [%+.2f, %+.2f] throughput; "
          "episodes with a true contact while moving A %d, B %d; with true S < S_p within the "
          "assumptions A %d, B %d" % (
              a.controller, n, 100 * mean, 100 * (mean - half), 100 * (mean + half),
              worse(A, "true_contacts_moving"), worse(B, "true_contacts_moving"),
              sum(1 for k in both if A[k]["true_ssm_violation_by_reason_s"]["within_assumptions"] > 0),
              sum(1 for k in both if B[k]["true_ssm_violation_by_reason_s"]["within_assumptions"] > 0)))


if __name__ == "__main__":
    main()
