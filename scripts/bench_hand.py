#!/usr/bin/env python3
"""BENCHMARKS.md, "A real hand": default `fcgrasp run` of real-size objects without and with
`--hand allegro_right` (no time budget: auto is none up to 2000 points), and the share of the top
100 force-closure grasps the hand can make (`grasp.require_hand_feasible=false` writes the top 100
by epsilon, each with its placement). Medians of --repeats runs.

    scripts/bench_hand.py [--build build] [--repeats 3] [--out /tmp/bench_hand]
"""
import argparse
import json
import pathlib
import statistics
import subprocess
import time

ROOT = pathlib.Path(__file__).resolve().parents[1]
DATA = ROOT.parent / "shared" / "data"
INPUTS = [
    ("duck (LineMOD mesh, mm)", [str(ROOT / "samples" / "duck.yaml")]),
    ("YCB mustard bottle", [str(DATA / "ycb_meshes" / "YcbMustardBottle" / "textured_simple_reoriented.obj")]),
    ("YCB banana", [str(DATA / "ycb_meshes" / "YcbBanana" / "textured_simple_reoriented.obj")]),
]


def run(binary, args, out):
    t = time.monotonic()
    p = subprocess.run([binary, "run", *args, "-o", str(out), "-q"], capture_output=True, text=True)
    wall = time.monotonic() - t
    if p.returncode != 0:
        raise SystemExit(f"bench_hand: {args}: exit {p.returncode}: {p.stderr.strip()}")
    return wall, json.loads((out / "grasps.json").read_text())


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--build", default=str(ROOT / "build"))
    ap.add_argument("--repeats", type=int, default=3)
    ap.add_argument("--out", default="/tmp/bench_hand")
    a = ap.parse_args()
    binary = str(pathlib.Path(a.build) / "bin" / "fcgrasp")
    out = pathlib.Path(a.out)
    out.mkdir(parents=True, exist_ok=True)
    rows = []
    for name, args in INPUTS:
        plain, hand = [], []
        for r in range(a.repeats):
            w0, d0 = run(binary, args, out / "plain")
            w1, d1 = run(binary, args + ["--hand", "allegro_right"], out / "hand")
            plain.append(w0)
            hand.append(w1)
        _, info = run(binary, args + ["--hand", "allegro_right", "--set",
                                      "grasp.require_hand_feasible=false"], out / "info")
        top = info["grasps"]
        feasible_top = sum(1 for g in top if g["hand"]["feasible"])
        causes = {}
        for g in top:
            causes[g["hand"]["cause"]] = causes.get(g["hand"]["cause"], 0) + 1
        sh = d1["stats"]["hand"]
        filters = d1["stats"].get("filters", {})
        removed = sum(filters.get(k, {}).get("removed", 0) for k in ("max_span", "min_contact_separation"))
        row = {
            "input": name,
            "points": d1["stats"]["num_points"],
            "plain_s": statistics.median(plain),
            "hand_s": statistics.median(hand),
            "ratio": statistics.median(hand) / statistics.median(plain),
            "written_plain": len(d0["grasps"]),
            "written_hand": len(d1["grasps"]),
            "top100_feasible": f"{feasible_top}/{len(top)}",
            "top100_causes": causes,
            "checked": sh["checked"],
            "feasible": sh["feasible"],
            "ms_per_check": 1000 * sh["seconds"] / max(1, sh["checked"]),
            "removed_by_derived_filters": removed,
            "limit_reached": sh["limit_reached"],
            "eps_best_plain": d0["grasps"][0]["epsilon"] if d0["grasps"] else None,
            "eps_best_hand": d1["grasps"][0]["epsilon"] if d1["grasps"] else None,
        }
        rows.append(row)
        print(json.dumps(row), flush=True)


if __name__ == "__main__":
    main()
