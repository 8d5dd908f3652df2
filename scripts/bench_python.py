#!/usr/bin/env python3
"""The Python binding's own cost: arrays in, result arrays out, against the C++ planner's time,
in-process, on the 1200-point duck with output_grasps=0 (every grasp returned).

    PYTHONPATH=build/python /usr/bin/python3 scripts/bench_python.py [--runs 5]

Each run calls fcgrasp.grasp() and reads the planner's own time (timings.plan_s, measured in
C++ around plan_grasps) and the binding's parts (input_s: arrays to C++; output_s: result arrays
and the stats summary) against the wall time of the whole call. Runs alternate between float32
and float64 inputs of the same points, so drifts of the shared machine fall on both.
"""
import argparse
import os
import pathlib
import statistics
import time

import numpy as np

import fcgrasp

ROOT = pathlib.Path(__file__).resolve().parents[1]

ap = argparse.ArgumentParser()
ap.add_argument("--runs", type=int, default=5)
ap.add_argument("--count", type=int, default=1200)
args = ap.parse_args()

duck = fcgrasp.load_mesh(ROOT / "samples" / "duck.ply", units="mm", count=args.count)
inputs = {"float32": (np.array(duck.positions), np.array(duck.normals)),
          "float64": (duck.positions.astype(np.float64), duck.normals.astype(np.float64))}
rows = []
for run in range(args.runs):
    for name, (p, n) in inputs.items():
        t = time.perf_counter()
        r = fcgrasp.grasp(p, n, output_grasps=0, diversity=False)
        wall = time.perf_counter() - t
        tm = r.timings
        rows.append((name, wall, tm["plan_s"], tm["input_s"], tm["output_s"], len(r)))
        print(f"{name}: {len(r)} grasps, wall {wall:.3f} s, planner {tm['plan_s']:.3f} s, "
              f"in {tm['input_s'] * 1e3:.2f} ms, out {tm['output_s'] * 1e3:.1f} ms", flush=True)

load = os.getloadavg()[0]
print(f"\nload average {load:.2f}; medians over {args.runs} runs of each input")
for name in inputs:
    sel = [r for r in rows if r[0] == name]
    med = lambda i: statistics.median(r[i] for r in sel)  # noqa: E731
    wall, plan, tin, tout = med(1), med(2), med(3), med(4)
    over = statistics.median((r[1] - r[2]) / r[2] for r in sel)
    parts = statistics.median((r[3] + r[4]) / r[2] for r in sel)
    print(f"| {name} | {sel[0][5]:,} | {plan:.2f} | {wall:.2f} | {tin * 1e3:.2f} | "
          f"{tout * 1e3:.0f} | {100 * parts:.2f}% | {100 * over:.2f}% |")
