#!/usr/bin/env python3
"""ε100 of the default search against the random baseline in the same time, on the analytic
shapes of `fcgrasp sample` (exact inward normals) and the duck (issue 9's judgement).

    /usr/bin/python3 scripts/bench_shapes.py build/bin/fcgrasp [--count 800] [--runs 1]

Per shape and seed: `fcgrasp grasp` with its defaults and `--output-grasps 100` (the exact ranking
and refinement), then the baseline `--method random --no-refine` and `--method random` (with
refinement) each given the default run's `total_s` as `--time-budget-s`, which bounds the whole
run. ε100 is the median ε of the written top 100 (16-edge inscribed cones, the same exact ranking
and diversity for all three).
"""
import argparse
import json
import os
import pathlib
import statistics
import subprocess
import tempfile

SHAPES = {
    "ellipsoid": ["ellipsoid"],
    "rounded_box": ["rounded_box"],
    "bent_tube": ["bent_tube"],
    "torus": ["torus"],
    "duck": [str(pathlib.Path(__file__).resolve().parents[1] / "samples" / "duck.ply"),
             "--units", "mm"],
}


def grasp(binary, pcd, out, *extra):
    subprocess.run([binary, "grasp", pcd, "-o", out, "--output-grasps", "100", "-q", *extra],
                   check=True)
    with open(out) as f:
        doc = json.load(f)
    eps = [g["epsilon"] for g in doc["grasps"]]
    return doc["stats"], (statistics.median(eps) if eps else 0.0), len(eps)


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("binary")
    ap.add_argument("--count", type=int, default=800)
    ap.add_argument("--runs", type=int, default=1)
    ap.add_argument("--shapes", nargs="*", default=list(SHAPES))
    args = ap.parse_args()
    print(f"load average {os.getloadavg()[0]:.2f} at the start; {args.count} points")
    print("| shape | seed | ours: time (s) | grasps found | exact | ε100 ours | ε100 random | "
          "ε100 random + refine | ours / random | ours / random + refine |")
    print("|---|---|---|---|---|---|---|---|---|---|")
    with tempfile.TemporaryDirectory() as tmp:
        for name in args.shapes:
            for seed in range(1, args.runs + 1):
                pcd = os.path.join(tmp, f"{name}_{seed}.pcd")
                subprocess.run([args.binary, "sample", *SHAPES[name], "-o", pcd, "--count",
                                str(args.count), "--seed", str(seed)], check=True,
                               capture_output=True)
                st, ours, n_ours = grasp(args.binary, pcd, os.path.join(tmp, "o.json"))
                budget = f"{st['total_s']:.3f}"
                _, rnd, n_rnd = grasp(args.binary, pcd, os.path.join(tmp, "r.json"), "--method",
                                      "random", "--no-refine", "--time-budget-s", budget)
                _, rref, n_rref = grasp(args.binary, pcd, os.path.join(tmp, "rr.json"),
                                        "--method", "random", "--time-budget-s", budget)

                def cell(v, n):
                    return f"{v:.4f}" + ("" if n == 100 else f" ({n})")

                print(f"| {name} | {seed} | {st['total_s']:.2f} | {st['num_grasps']:,} | "
                      f"{'yes' if st['ranking_exact'] else 'no'} | {cell(ours, n_ours)} | "
                      f"{cell(rnd, n_rnd)} | {cell(rref, n_rref)} | "
                      f"{ours / rnd if rnd else float('inf'):.2f}x | "
                      f"{ours / rref if rref else float('inf'):.2f}x |", flush=True)


if __name__ == "__main__":
    main()
