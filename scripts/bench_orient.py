#!/usr/bin/python3
"""bench_orient: how many normals orient_normals turns inward, and how fast, on real scans and on
synthetic shapes with holes, noise and stray points, beside Open3D's consistent tangent plane
(Hoppe et al. 1992) measured in the same run. The table of BENCHMARKS.md, "Orientation".

    scripts/bench_orient.py BUILD [--methods raycast consistent] [--runs 3] [--only NAME]

For each input it runs `BUILD/bin/fcgrasp run CONFIG --no-grasp --until orient_normals
--dump-stages` once per method (--set stages.orient_normals.method=M), and reads:
- the cloud before orientation (the stage before orient_normals, with its estimated normals);
- the oriented cloud and the stage's seconds from stages.json (median of --runs runs).

Each oriented normal is compared with the true inward normal at the nearest point of the true
surface (a dense area sample of the reference mesh, or of the analytic shape); points farther
than --max-distance-mm from it (stray points, which have no true normal) are left out of the
percentage. Open3D gets the cloud before orientation, with the same normals and k as
estimate_normals; since it cannot tell inside from outside, its figure is the better of both
signs ("consistent"), and its time is the median of --runs runs.

Inputs: the ten real Stanford bunny scans fused (the issue's setup: voxel 3 mm, k 20, no outlier
removal; and samples/bunny_scans.yaml as it is) against the zippered reconstruction (full
resolution from ../shared/data when present, else the repository's res2 copy); the duck seen
by 12 rendered depth views (samples/duck_depth_views.yaml) against the duck mesh; and held-out
synthetic shapes (a torus, an ellipsoid and the YCB mustard bottle, sampled by area) with 6 holes
cut out, Gaussian noise of 0.3 mm and 1% stray points in their bounding box. A benchmark only:
nothing in the build or the tests needs Open3D or scipy (apt-get install python3-open3d
python3-scipy).
"""
import argparse
import json
import math
import os
import statistics
import subprocess
import sys
import tempfile
import time

try:
    import numpy as np
    import open3d as o3d
    from scipy.spatial import cKDTree
except ImportError as e:
    sys.exit(f"bench_orient: error: {e}; apt-get install python3-open3d python3-scipy "
             "and run with /usr/bin/python3")

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))


def read_pcd(path):
    """Positions and normals of an fcgrasp points PCD (ASCII or binary, float32 fields)."""
    with open(path, "rb") as f:
        header = {}
        while True:
            line = f.readline().decode("ascii").strip()
            key, _, value = line.partition(" ")
            header[key] = value.split()
            if key == "DATA":
                break
        fields = header["FIELDS"]
        n = int(header["POINTS"][0])
        if header["DATA"][0] == "ascii":
            data = np.loadtxt(f, dtype=np.float64, ndmin=2)
        else:
            data = np.frombuffer(f.read(), dtype=np.float32, count=n * len(fields))
            data = data.reshape(n, len(fields)).astype(np.float64)
    col = {name: i for i, name in enumerate(fields)}
    pos = data[:, [col["x"], col["y"], col["z"]]]
    nrm = data[:, [col["normal_x"], col["normal_y"], col["normal_z"]]] if "normal_x" in col \
        else None
    extra = {k: data[:, i] for k, i in col.items()
             if k not in ("x", "y", "z", "normal_x", "normal_y", "normal_z")}
    return pos, nrm, extra


def write_pcd(path, pos):
    with open(path, "w") as f:
        f.write("# .PCD v0.7\nVERSION 0.7\nFIELDS x y z\nSIZE 4 4 4\nTYPE F F F\nCOUNT 1 1 1\n"
                f"WIDTH {len(pos)}\nHEIGHT 1\nVIEWPOINT 0 0 0 1 0 0 0\nPOINTS {len(pos)}\n"
                "DATA ascii\n")
        np.savetxt(f, pos, fmt="%.7f")


def read_mesh(path, scale=1.0):
    mesh = o3d.io.read_triangle_mesh(path)
    v = np.asarray(mesh.vertices, dtype=np.float64) * scale
    t = np.asarray(mesh.triangles, dtype=np.int64)
    return v, t


def sample_mesh(v, t, count, rng):
    """Area-uniform samples of a triangle mesh with the faces' outward normals (the winding)."""
    a, b, c = v[t[:, 0]], v[t[:, 1]], v[t[:, 2]]
    cross = np.cross(b - a, c - a)
    area = 0.5 * np.linalg.norm(cross, axis=1)
    keep = area > 0
    a, b, c, cross, area = a[keep], b[keep], c[keep], cross[keep], area[keep]
    face = rng.choice(len(area), size=count, p=area / area.sum())
    r1 = np.sqrt(rng.random(count))[:, None]
    r2 = rng.random(count)[:, None]
    p = (1 - r1) * a[face] + r1 * (1 - r2) * b[face] + r1 * r2 * c[face]
    n = cross[face] / np.linalg.norm(cross[face], axis=1)[:, None]
    # Outward when the mesh's signed volume is positive.
    volume = np.einsum("ij,ij->i", a, np.cross(b, c)).sum() / 6.0
    return p, (n if volume > 0 else -n)


def torus(count, rng, R=0.08, r=0.03):
    # Area-uniform: reject by the area element (R + r cos v).
    out = []
    while sum(len(o) for o in out) < count:
        u = rng.random(count) * 2 * math.pi
        w = rng.random(count) * 2 * math.pi
        keep = rng.random(count) * (R + r) < R + r * np.cos(w)
        u, w = u[keep], w[keep]
        out.append(np.stack([u, w], axis=1))
    uw = np.concatenate(out)[:count]
    u, w = uw[:, 0], uw[:, 1]
    p = np.stack([(R + r * np.cos(w)) * np.cos(u), (R + r * np.cos(w)) * np.sin(u),
                  r * np.sin(w)], axis=1)
    n = np.stack([np.cos(w) * np.cos(u), np.cos(w) * np.sin(u), np.sin(w)], axis=1)
    return p, n


def ellipsoid(count, rng, axes=(0.06, 0.04, 0.03)):
    # Dense uniform-by-parameter samples thinned by the area element, then the outward normal.
    a = np.array(axes)
    out_p, out_n = [], []
    while sum(len(p) for p in out_p) < count:
        d = rng.normal(size=(4 * count, 3))
        d /= np.linalg.norm(d, axis=1)[:, None]
        p = d * a
        n = p / a ** 2
        # Density of p from the sphere map is proportional to 1 / (|n| * prod(a)); keep by |n|.
        w = np.linalg.norm(n, axis=1)
        keep = rng.random(len(w)) < w / w.max()
        out_p.append(p[keep])
        out_n.append((n / w[:, None])[keep])
    return np.concatenate(out_p)[:count], np.concatenate(out_n)[:count]


def plate(count, rng, size=(0.10, 0.06, 0.003)):
    """A thin box, sampled by area: its two large faces 3 mm apart, about two point spacings at
    6000 points, so the nearest neighbours of a point include points of the other face."""
    s = np.array(size)
    areas = np.array([s[1] * s[2], s[0] * s[2], s[0] * s[1]])
    axis = rng.choice(3, size=count, p=areas / areas.sum())
    side = np.where(rng.random(count) < 0.5, -1.0, 1.0)
    p = (rng.random((count, 3)) - 0.5) * s
    p[np.arange(count), axis] = 0.5 * side * s[axis]
    n = np.zeros((count, 3))
    n[np.arange(count), axis] = side
    return p, n


def corrupt(p, rng, holes=6, hole_radius_frac=0.12, noise_m=0.0003, stray=0.01):
    """Cuts `holes` holes, adds Gaussian noise along every axis, then 1% stray points."""
    diag = np.linalg.norm(p.max(0) - p.min(0))
    keep = np.ones(len(p), bool)
    for c in p[rng.choice(len(p), holes, replace=False)]:
        keep &= np.linalg.norm(p - c, axis=1) > hole_radius_frac * diag / 2
    q = p[keep] + rng.normal(scale=noise_m, size=(keep.sum(), 3))
    lo, hi = p.min(0), p.max(0)
    strays = lo + (hi - lo) * rng.random((int(stray * len(q)), 3))
    return np.concatenate([q, strays])


class Truth:
    """The true surface as dense samples with their inward normals."""

    def __init__(self, points, inward):
        self.tree = cKDTree(points)
        self.inward = inward

    def score(self, pos, nrm, max_distance_m, confidence=None, threshold=0.5):
        """(share inward, points scored, share of the wrong ones with confidence >= threshold,
        share of the confident ones that are right)."""
        d, i = self.tree.query(pos)
        on = d <= max_distance_m
        agree = np.einsum("ij,ij->i", nrm[on], self.inward[i[on]]) > 0
        frac = float(agree.mean()) if on.any() else float("nan")
        if confidence is None:
            return frac, int(on.sum())
        sure = confidence[on] >= threshold
        wrong_sure = float((~agree & sure).sum() / max(1, (~agree).sum()))
        right_of_sure = float((agree & sure).sum() / max(1, sure.sum()))
        return frac, int(on.sum()), wrong_sure, right_of_sure, float(sure.mean())


def run_fcgrasp(build, config, method, tmp, runs, extra_set):
    out = os.path.join(tmp, "run")
    seconds = []
    for _ in range(runs):
        subprocess.run(["rm", "-rf", out], check=True)
        cmd = [os.path.join(build, "bin", "fcgrasp"), "run", config, "--no-grasp", "--until",
               "orient_normals", "--dump-stages", "-q", "-o", out,
               "--set", f"stages.orient_normals.method={method}"] + \
            [a for s in extra_set for a in ("--set", s)]
        subprocess.run(cmd, check=True)
        stages = json.load(open(os.path.join(out, "stages.json")))["stages"]
        orient = [s for s in stages if s["name"] == "orient_normals"][0]
        seconds.append(orient["seconds"])
    names = sorted(os.listdir(os.path.join(out, "stages")))
    at = [i for i, n in enumerate(names) if n.endswith("orient_normals.pcd")][0]
    before = read_pcd(os.path.join(out, "stages", names[at - 1]))
    after = read_pcd(os.path.join(out, "stages", names[at]))
    return statistics.median(seconds), before, after, orient


def open3d_orient(pos, nrm, k, runs):
    seconds, result = [], None
    for _ in range(runs):
        pc = o3d.geometry.PointCloud(o3d.utility.Vector3dVector(pos))
        pc.normals = o3d.utility.Vector3dVector(nrm)
        t = time.perf_counter()
        pc.orient_normals_consistent_tangent_plane(k)
        seconds.append(time.perf_counter() - t)
        result = np.asarray(pc.normals)
    return statistics.median(seconds), result


def inputs(tmp, rng):
    """(name, config path, Truth, estimate_normals k)."""
    # The full-resolution reconstruction when the shared data is there: the repository's res2
    # copy (8171 faces) is up to a millimetre off the scans where two sheets are close (the ears,
    # the base), and there the nearest face can belong to the other sheet (0.15% of the fused
    # points at voxel 3 mm).
    full = "/work/shared/data/stanford_bunny_scans/reconstruction/bun_zipper.ply"
    reference = full if os.path.exists(full) else \
        os.path.join(ROOT, "tests/data/bunny_scans/bun_zipper_res2.ply")
    print(f"bunny reference: {reference}", file=sys.stderr)
    bunny_v, bunny_t = read_mesh(reference)
    p, n = sample_mesh(bunny_v, bunny_t, 1000000, rng)
    bunny = Truth(p, -n)
    issue_cfg = os.path.join(tmp, "bunny_issue.yaml")
    with open(issue_cfg, "w") as f:
        f.write(f"source: {{ type: pcd, conf: {ROOT}/tests/data/bunny_scans/bun_pcd.conf }}\n"
                "stages:\n  - voxel_downsample: { leaf_size: 0.003 }\n"
                "  - estimate_normals: { k: 20 }\n  - orient_normals: {}\n")
    yield "bunny fused (voxel 3 mm, k 20)", issue_cfg, bunny, 20
    yield "bunny fused (samples/bunny_scans.yaml)", os.path.join(ROOT, "samples/bunny_scans.yaml"), \
        bunny, 16
    duck_v, duck_t = read_mesh(os.path.join(ROOT, "samples/duck.ply"), 0.001)
    p, n = sample_mesh(duck_v, duck_t, 400000, rng)
    yield "duck, 12 depth views (samples/duck_depth_views.yaml)", \
        os.path.join(ROOT, "samples/duck_depth_views.yaml"), Truth(p, -n), 16
    shapes = [("torus R 8 cm r 3 cm", torus), ("ellipsoid 12x8x6 cm", ellipsoid),
              ("plate 10x6x0.3 cm", plate)]
    mustard = "/work/shared/data/ycb_meshes/YcbMustardBottle/textured_simple_reoriented.obj"
    if os.path.exists(mustard):  # the shared data, outside the repository
        mustard_v, mustard_t = read_mesh(mustard)
        shapes.append(("YCB mustard bottle", lambda c, r: sample_mesh(mustard_v, mustard_t, c, r)))
    for name, make in shapes:
        p, n = make(6000, rng)
        dense_p, dense_n = make(300000, rng)
        cloud = corrupt(p, rng)
        path = os.path.join(tmp, name.split()[0] + ".pcd")
        write_pcd(path, cloud)
        cfg = os.path.join(tmp, name.split()[0] + ".yaml")
        with open(cfg, "w") as f:
            f.write(f"source: {{ type: pcd, path: {path} }}\n"
                    "stages:\n  - estimate_normals: { k: 16 }\n  - orient_normals: {}\n")
        yield f"{name}, holes, noise, 1% stray", cfg, Truth(dense_p, -dense_n), 16


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("build")
    ap.add_argument("--methods", nargs="+", default=["raycast", "consistent"])
    ap.add_argument("--runs", type=int, default=3)
    ap.add_argument("--only", default="")
    ap.add_argument("--max-distance-mm", type=float, default=2.0)
    ap.add_argument("--set", action="append", default=[], help="extra --set for fcgrasp run")
    ap.add_argument("--label", default="", help="a label for the rows (e.g. before)")
    args = ap.parse_args()
    rng = np.random.default_rng(1)
    rows = []
    with tempfile.TemporaryDirectory() as tmp:
        for name, cfg, truth, k in inputs(tmp, rng):
            if args.only and args.only not in name:
                continue
            row = {"input": name}
            before = None
            for method in args.methods:
                try:
                    s, before, after, orient = run_fcgrasp(args.build, cfg, method, tmp,
                                                           args.runs, args.set)
                except subprocess.CalledProcessError:
                    row[method] = None  # e.g. viewpoint on a cloud without sensors
                    continue
                conf = after[2].get("orientation_confidence")
                scores = truth.score(after[0], after[1], args.max_distance_mm / 1000, conf)
                frac, scored = scores[0], scores[1]
                row[method] = {"inward": frac, "seconds": s, "points": len(after[0]),
                               "scored": scored,
                               "confident": scores[4] if conf is not None else None,
                               "inward_of_confident": scores[3] if conf is not None else None,
                               "wrong_but_confident": scores[2] if conf is not None else None,
                               "counters": {k2: v for k2, v in orient.items()
                                            if k2 not in ("name", "seconds")}}
            s, o3 = open3d_orient(before[0], before[1], k, args.runs)
            frac, scored = truth.score(before[0], o3, args.max_distance_mm / 1000)
            row["open3d"] = {"consistent": max(frac, 1 - frac), "sign_right": bool(frac >= 0.5),
                             "seconds": s}
            rows.append(row)
            print(json.dumps(row), flush=True)
    label = f" ({args.label})" if args.label else ""
    print(f"\n| input | " + " | ".join(f"{m}{label} inward, ms" for m in args.methods) +
          " | Open3D tangent plane, best sign, ms |")
    print("|---|" + "---|" * (len(args.methods) + 1))
    for r in rows:
        cells = [f"{100 * r[m]['inward']:.2f}%, {1000 * r[m]['seconds']:.0f}" if r[m] else "-"
                 for m in args.methods]
        o = r["open3d"]
        cells.append(f"{100 * o['consistent']:.2f}%, {1000 * o['seconds']:.0f}")
        print(f"| {r['input']} | " + " | ".join(cells) + " |")


if __name__ == "__main__":
    main()
