#!/usr/bin/env python3
"""The bounded default against the unbounded search (issue 26): wall time, peak memory and ε100
(the median ε of the written top 100) of `fcgrasp grasp` with its defaults, against the same run
with `--max-sample-members 0` (the paper's search, every member of every sample point) with and
without the proven bound's pruning, and the random baseline with refinement given the default
run's time.

    /usr/bin/python3 scripts/bench_bounded.py build/bin/fcgrasp [--runs 3] [--unbounded]

Shapes, with exact inward normals: the paper's torus (2000 points uniform by area, R 50 mm,
r 20 mm; θ 10°, D 4, m 10, K 8: the defaults), a concave waist (two spheres of radius 30 mm with
centres 40 mm apart, 500 points uniform on their union's surface), and the duck mesh through
`fcgrasp sample` (1200 points). The default runs are repeated `--runs` times (their medians are
quoted); the unbounded ones once (`--unbounded`; minutes each): their grasps are reproducible. The
waist's unbounded reference is given 120 s (its complete search runs for many minutes).
"""
import argparse
import json
import math
import os
import pathlib
import random
import statistics
import subprocess
import tempfile

ROOT = pathlib.Path(__file__).resolve().parents[1]


def write_pcd(path, points):
    with open(path, "w") as f:
        f.write("# .PCD v0.7\nVERSION 0.7\nFIELDS x y z normal_x normal_y normal_z\n"
                "SIZE 4 4 4 4 4 4\nTYPE F F F F F F\nCOUNT 1 1 1 1 1 1\n"
                f"WIDTH {len(points)}\nHEIGHT 1\nVIEWPOINT 0 0 0 1 0 0 0\n"
                f"POINTS {len(points)}\nDATA ascii\n")
        for p, n in points:
            f.write("%.7f %.7f %.7f %.7f %.7f %.7f\n" % (*p, *n))


def unit(rng):
    while True:
        v = [rng.gauss(0, 1) for _ in range(3)]
        n = math.sqrt(sum(x * x for x in v))
        if n > 1e-9:
            return [x / n for x in v]


def torus(n, rng, R=0.05, r=0.02):
    out = []
    while len(out) < n:
        u, v = rng.uniform(0, 2 * math.pi), rng.uniform(0, 2 * math.pi)
        if rng.uniform(0, 1) > (R + r * math.cos(v)) / (R + r):  # uniform by area
            continue
        d = [math.cos(v) * math.cos(u), math.cos(v) * math.sin(u), math.sin(v)]
        c = [R * math.cos(u), R * math.sin(u), 0.0]
        out.append(([c[k] + r * d[k] for k in range(3)], [-x for x in d]))
    return out


def waist(n, rng, r=0.03, half=0.02):
    centres = [(0.0, 0.0, -half), (0.0, 0.0, half)]
    out = []
    while len(out) < n:
        k = rng.randrange(2)
        d = unit(rng)
        p = [centres[k][j] + r * d[j] for j in range(3)]
        other = centres[1 - k]
        if math.dist(p, other) < r:  # inside the other sphere: not on the union's surface
            continue
        out.append((p, [-x for x in d]))
    return out


def run(binary, pcd, out, *extra):
    cmd = ["/usr/bin/time", "-f", "%e %M", binary, "grasp", pcd, "-o", out, "--output-grasps",
           "100", "-q", *extra]
    r = subprocess.run(cmd, check=True, capture_output=True, text=True)
    wall, kb = r.stderr.strip().splitlines()[-1].split()
    with open(out) as f:
        doc = json.load(f)
    eps = [g["epsilon"] for g in doc["grasps"]]
    return {"wall": float(wall), "gb": int(kb) / 1e6, "eps100": statistics.median(eps),
            "found": doc["stats"]["num_grasps"], "search_s": doc["stats"]["search_s"],
            "total_s": doc["stats"]["total_s"], "proven": doc["stats"].get("top_n_proven")}


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("binary")
    ap.add_argument("--runs", type=int, default=3)
    ap.add_argument("--unbounded", action="store_true")
    args = ap.parse_args()
    rng = random.Random(1)
    print(f"load average {os.getloadavg()[0]:.2f} at the start; {os.cpu_count()} cores")
    print("| shape | run | wall (s) | peak (GB) | grasps found | ε100 | vs unbounded |")
    print("|---|---|---|---|---|---|---|")
    with tempfile.TemporaryDirectory() as tmp:
        shapes = {}
        shapes["torus 2000"] = os.path.join(tmp, "torus.pcd")
        write_pcd(shapes["torus 2000"], torus(2000, rng))
        shapes["concave waist 500"] = os.path.join(tmp, "waist.pcd")
        write_pcd(shapes["concave waist 500"], waist(500, rng))
        shapes["duck 1200"] = os.path.join(tmp, "duck.pcd")
        subprocess.run([args.binary, "sample", str(ROOT / "samples" / "duck.ply"), "--units",
                        "mm", "-o", shapes["duck 1200"], "--count", "1200", "--seed", "1"],
                       check=True, capture_output=True)
        out = os.path.join(tmp, "g.json")
        for name, pcd in shapes.items():
            default = [run(args.binary, pcd, out) for _ in range(args.runs)]
            med = {k: statistics.median(r[k] for r in default) for k in ("wall", "gb")}
            eps = default[0]["eps100"]
            ref = None
            rows = []
            if args.unbounded:
                # The waist's complete search runs for many minutes: its reference is the
                # issue's, a run of the paper's search given 120 s.
                budget = ["--time-budget-s", "120"] if name.startswith("concave") else []
                full = run(args.binary, pcd, out, "--max-sample-members", "0", *budget)
                ref = full["eps100"]
                label = "unbounded, pruned" + (", 120 s budget" if budget else "")
                rows.append((label, full))
                if not budget:
                    rows.append(("unbounded, --no-prune",
                                 run(args.binary, pcd, out, "--max-sample-members", "0",
                                     "--no-prune")))
            rnd = [run(args.binary, pcd, out, "--method", "random", "--time-budget-s",
                       f"{r['total_s']:.3f}") for r in default[:1]]
            rel = (lambda e: f"{e / ref * 100:.1f}%") if ref else (lambda e: "")
            print(f"| {name} | default (median of {args.runs}) | {med['wall']:.2f} | "
                  f"{med['gb']:.2f} | {default[0]['found']} | {eps:.4f} | {rel(eps)} |")
            for label, r in rows:
                print(f"| {name} | {label} | {r['wall']:.1f} | {r['gb']:.2f} | {r['found']} | "
                      f"{r['eps100']:.4f} | {rel(r['eps100'])} |")
            r = rnd[0]
            print(f"| {name} | random + refine, the default's time | {r['wall']:.2f} | "
                  f"{r['gb']:.2f} | | {r['eps100']:.4f} | {rel(r['eps100'])} "
                  f"(default / random {eps / r['eps100']:.2f}×) |")


if __name__ == "__main__":
    main()
