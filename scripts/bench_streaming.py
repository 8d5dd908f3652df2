#!/usr/bin/env python3
"""Issue 16's table: `fcgrasp run` on the duck and the torus at growing point counts, with its
defaults (streaming, grasp.time_budget_s: auto), then with 10% and 50% of the budget.

Usage: python3 scripts/bench_streaming.py BUILD_DIR [--counts 1200 2400 4000 8000]
Prints a Markdown table: time, peak memory (GNU time's maximum resident set size), grasps written,
best and median ε of the top 100, and ε100 after 10%, 50% and 100% of the budget. A run without a
budget (up to 2000 points) takes its own total time as the budget of the shorter runs.
"""
import argparse, json, os, statistics, subprocess, sys, tempfile

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))


def run(binary, shape, count, extra, out):
    if shape == "duck":
        args = [binary, "run", os.path.join(ROOT, "samples", "duck.ply"), "--count", str(count)]
    else:
        args = [binary, "run", os.path.join(ROOT, "samples", "torus.yaml"),
                "--set", f"source.count={count}"]
    args += ["-q", "-o", out] + extra
    timed = ["/usr/bin/time", "-f", "%e %M"] + args
    p = subprocess.run(timed, capture_output=True, text=True)
    if p.returncode != 0:
        sys.exit(f"{' '.join(args)} failed: {p.stderr}")
    wall, kb = p.stderr.strip().splitlines()[-1].split()
    doc = json.load(open(os.path.join(out, "grasps.json")))
    eps = [g["epsilon"] for g in doc["grasps"]][:100]
    return {"wall": float(wall), "gb": int(kb) / 1e6, "written": len(doc["grasps"]),
            "best": max(eps) if eps else 0.0, "median": statistics.median(eps) if eps else 0.0,
            "stats": doc["stats"], "budget": doc["parameters"]["time_budget_s"]}


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("build")
    ap.add_argument("--counts", type=int, nargs="+", default=[1200, 2400, 4000, 8000])
    ap.add_argument("--shapes", nargs="+", default=["duck", "torus"])
    a = ap.parse_args()
    binary = os.path.join(a.build, "bin", "fcgrasp")
    print("| shape | points | time (s) | peak memory (GB) | written | best ε | median ε (top 100) "
          "| ε100 at 10% | at 50% | at 100% | budget (s) | grasps found | exact |")
    print("|---|---|---|---|---|---|---|---|---|---|---|---|---|")
    with tempfile.TemporaryDirectory() as tmp:
        for shape in a.shapes:
            for n in a.counts:
                full = run(binary, shape, n, [], os.path.join(tmp, "full"))
                budget = full["budget"] if full["budget"] > 0 else full["wall"]
                part = {}
                for share in (0.1, 0.5):
                    r = run(binary, shape, n, ["--set", f"grasp.time_budget_s={share * budget:.3f}"],
                            os.path.join(tmp, f"p{share}"))
                    part[share] = r["median"]
                st = full["stats"]
                found = f"{st['num_grasps']:,}" + (" (est.)" if st.get("num_grasps_estimated") else "")
                print(f"| {shape} | {n} | {full['wall']:.1f} | {full['gb']:.2f} | {full['written']} "
                      f"| {full['best']:.4f} | {full['median']:.4f} | {part[0.1]:.4f} "
                      f"| {part[0.5]:.4f} | {full['median']:.4f} | {budget:.1f} | {found} "
                      f"| {'yes' if st['ranking_exact'] else 'no'} |", flush=True)


if __name__ == "__main__":
    main()
