#!/usr/bin/env python3
"""A default `fcgrasp run`'s wall time and ε100 against the unbounded run's (issue 26's latency
aim): the duck mesh, the YCB banana and the real Kinect frame's picked box.

    /usr/bin/python3 scripts/bench_latency.py build/bin/fcgrasp [--runs 3] [--data ../shared/data]

Each input runs `--runs` times with the defaults (the median wall time is quoted, the process's
whole life: reading, stages, search, ranking, pictures) and once with
`--set grasp.max_sample_members=0` (the paper's search, every member of every sample point; its
ε100 is the reference). ε100 is the median ε of the written grasps (the default 100 of
`fcgrasp run`). Grasps are reproducible, so one unbounded run suffices for the reference.
"""
import argparse
import json
import os
import pathlib
import statistics
import subprocess
import tempfile
import time

ROOT = pathlib.Path(__file__).resolve().parents[1]


def run(binary, source, out, *extra):
    t = time.perf_counter()
    subprocess.run([binary, "run", source, "-o", out, "-q", *extra], check=True,
                   capture_output=True)
    wall = time.perf_counter() - t
    with open(os.path.join(out, "grasps.json")) as f:
        doc = json.load(f)
    eps = [g["epsilon"] for g in doc["grasps"]]
    return wall, (statistics.median(eps) if eps else 0.0), len(eps)


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("binary")
    ap.add_argument("--runs", type=int, default=3)
    ap.add_argument("--data", default=str(ROOT.parent / "shared" / "data"))
    args = ap.parse_args()
    inputs = {"duck mesh": [str(ROOT / "samples" / "duck.ply")],
              "Kinect frame, box picked": [str(ROOT / "samples" / "kinect_depth.yaml")]}
    banana = pathlib.Path(args.data) / "ycb_meshes" / "YcbBanana" / "textured_simple_reoriented.obj"
    if banana.exists():
        inputs["YCB banana"] = [str(banana)]
    print(f"load average {os.getloadavg()[0]:.2f} at the start; {os.cpu_count()} cores")
    print("| input | default wall (s), median of runs | runs (s) | grasps | ε100 default | "
          "unbounded wall (s) | ε100 unbounded | default / unbounded |")
    print("|---|---|---|---|---|---|---|---|")
    with tempfile.TemporaryDirectory() as tmp:
        for i, (name, cmd) in enumerate(inputs.items()):
            runs = [run(args.binary, *cmd, os.path.join(tmp, f"{i}_{k}"))
                    for k in range(args.runs)]
            walls = [r[0] for r in runs]
            full = run(args.binary, *cmd, os.path.join(tmp, f"{i}_u"),
                       "--set", "grasp.max_sample_members=0")
            eps = runs[0][1]
            print(f"| {name} | {statistics.median(walls):.2f} | "
                  f"{', '.join(f'{w:.2f}' for w in walls)} | {runs[0][2]} | {eps:.4f} | "
                  f"{full[0]:.1f} | {full[1]:.4f} | {eps / full[1] * 100:.1f}% |")


if __name__ == "__main__":
    main()
