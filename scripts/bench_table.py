#!/usr/bin/env python3
"""The medians of a `make bench` run (bench/results.json, Google Benchmark's
JSON) as a Markdown table, with the ratios docs/benchmarks.md quotes.

    python3 scripts/bench_table.py [bench/results.json]
"""
import json
import sys

UNITS = {"ns": 1.0, "us": 1e3, "ms": 1e6, "s": 1e9}
# (numerator, denominator, what the ratio says)
RATIOS = [
    ("BM_SegmentPoint_FCL", "BM_SegmentPoint_Ours", "segment-point: FCL / ours"),
    ("BM_SegmentSegment_FCL", "BM_SegmentSegment_Ours", "segment-segment: FCL / ours"),
    ("BM_SegmentTriangle_FCL", "BM_SegmentTriangle_Ours", "segment-triangle: FCL / ours"),
    ("BM_SegmentSphere_FCL", "BM_SegmentSphere_Ours", "segment-sphere: FCL / ours"),
    ("BM_SegmentBox_FCL", "BM_SegmentBox_Ours", "segment-box: FCL / ours"),
    ("BM_FieldNaive", "BM_FieldSkeleton", "field: naive / ours"),
    ("BM_StaticQuadrature", "BM_StaticClosedForm", "static part: quadrature / closed form"),
]


def fmt(ns):
    for unit, scale in (("ms", 1e6), ("µs", 1e3)):
        if ns >= scale:
            return f"{ns / scale:.3g} {unit}"
    return f"{ns:.3g} ns"


def main(path):
    doc = json.load(open(path))
    medians, counters = {}, {}
    for b in doc["benchmarks"]:
        if b.get("aggregate_name") != "median":
            continue
        name = b["run_name"]
        medians[name] = b["real_time"] * UNITS[b["time_unit"]]
        counters[name] = {k: v for k, v in b.items()
                          if k in ("tested_per_query", "nodes_per_query", "p50_us", "p99_us",
                                   "p999_us", "max_us", "triangles", "ns_per_pair", "exact_share")}
    ctx = doc["context"]
    print(f"run {ctx['date']}, {ctx['num_cpus']} CPUs at {ctx['mhz_per_cpu']} MHz, "
          f"library {ctx['library_build_type']}\n")
    print("| benchmark | median | counters |\n|---|---:|---|")
    for name, ns in medians.items():
        extra = ", ".join(f"{k} {v:.4g}" for k, v in counters[name].items())
        print(f"| `{name}` | {fmt(ns)} | {extra} |")
    print("\n| ratio | value |\n|---|---:|")
    for num, den, what in RATIOS:
        if num in medians and den in medians:
            print(f"| {what} | {medians[num] / medians[den]:.3g}× |")
    for t in ("100", "1000", "10000", "100000"):
        ours, brute, fcl = (medians.get(f"{b}/{t}") for b in
                            ("BM_MeshClosest", "BM_MeshClosestBruteForce", "BM_MeshClosest_FCL"))
        if ours and brute and fcl:
            print(f"| mesh of ~{t} triangles: brute force / ours, FCL / ours | "
                  f"{brute / ours:.3g}×, {fcl / ours:.3g}× |")


if __name__ == "__main__":
    main(sys.argv[1] if len(sys.argv) > 1 else "bench/results.json")
