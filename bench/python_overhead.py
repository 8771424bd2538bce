#!/usr/bin/env python3
"""The cost of the Python layer: DangerField.evaluate from Python against the
same C++ work in a loop in the same process (dangerfield._evaluate_loop), on
the paper's person (examples/eval_person.json) and on a cloud of 10^4
points; and what building a PointCloud costs with and without a copy.
Medians of --repeats runs of --number calls each (docs/benchmarks.md).

    PYTHONPATH=build-release/python python3 bench/python_overhead.py
"""
import argparse
import json
import os
import statistics
import timeit

import numpy as np

import dangerfield as df



def median_us(fn, number, repeats):
    return 1e6 * statistics.median(t / number for t in timeit.repeat(fn, number=number, repeat=repeats))


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--number", type=int, default=20000)
    parser.add_argument("--repeats", type=int, default=15)
    args = parser.parse_args()
    here = os.path.dirname(os.path.abspath(__file__))
    query = json.load(open(os.path.join(here, "..", "examples", "eval_person.json")))
    robot = df.load_robot(query["robot"])
    q, qd = np.array(query["q"]), np.array(query["qd"])
    person = [df.obstacle(o) for o in query["obstacles"]]
    field = df.DangerField(robot, query["params"], max_obstacles=len(person), max_cloud_points=10000)
    n, r = args.number, args.repeats

    cpp = statistics.median(1e6 * df._evaluate_loop(field, q, qd, person, None, n) for _ in range(r))
    py = median_us(lambda: field.evaluate(q, qd, person), n, r)
    pairs = median_us(lambda: field.evaluate(q, qd, person).pairs, n // 4, r)
    once = median_us(lambda: df.evaluate(robot, q, qd, person, query["params"]), n // 4, r)
    print(f"the paper's person ({len(person)} primitives, {len(robot.link_names)} links):")
    print(f"  C++ loop                  {cpp:8.2f} us")
    print(f"  DangerField.evaluate      {py:8.2f} us   overhead {py - cpp:5.2f} us")
    print(f"  ... and reading .pairs    {pairs:8.2f} us")
    print(f"  dangerfield.evaluate      {once:8.2f} us   (a field built per call)")

    rng = np.random.default_rng(1)
    points = rng.uniform([0.3, -0.6, 0.2], [1.2, 0.6, 1.6], size=(10000, 3))
    rows = np.ascontiguousarray(points.T)
    cloud = df.PointCloud(rows)
    nc = max(1, n // 200)
    cpp_c = statistics.median(1e6 * df._evaluate_loop(field, q, qd, [], cloud, nc) for _ in range(r))
    py_c = median_us(lambda: field.evaluate(q, qd, [], cloud), nc, r)
    build_rows = median_us(lambda: df.PointCloud(rows), n // 10, r)
    build_copy = median_us(lambda: df.PointCloud(points), n // 100, r)
    print(f"a cloud of {len(cloud)} points (shares the array's memory: {np.shares_memory(cloud.points, rows)}):")
    print(f"  C++ loop                  {cpp_c:8.2f} us")
    print(f"  DangerField.evaluate      {py_c:8.2f} us   overhead {py_c - cpp_c:5.2f} us")
    print(f"  PointCloud((3, N) rows)   {build_rows:8.2f} us   (no copy)")
    print(f"  PointCloud((N, 3) C)      {build_copy:8.2f} us   (one transposing copy)")


if __name__ == "__main__":
    main()
