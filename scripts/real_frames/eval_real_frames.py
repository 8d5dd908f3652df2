#!/usr/bin/python3
"""Evaluate fcgrasp's grasps on real frames against measured ground truths.

Grasps against a truth surface (duck pose + mesh, box cuboid; optional extra surfaces such as
the laptop's seen points for the "rests on a real surface" check):

    eval_real_frames.py --grasps OUT/grasps.json --truth bench/truths/lmo_duck_pose.json \
        [--data /work/shared/data] [--top 10] [--json result.json]
    eval_real_frames.py --grasps OUT/grasps.json --truth bench/truths/kinect_box.json \
        --surface bench/truths/kinect_laptop.json

Segmentation of an mOSD scene (and, with --grasps, which labelled objects got grasps):

    eval_real_frames.py --mosd /work/shared/data/pcl_mosd_table_scenes/test0.pcd \
        --objects OUT/objects.png [--grasps OUT/grasps.json] [--json result.json]

Self-checks (synthetic grasps on a cuboid, the LZF/PCD reader on test0.pcd, the mesh query):

    eval_real_frames.py --self-test [--data /work/shared/data]

Per grasp (the top --top of the file; its order is the ranking): each contact is moved to the
nearest point of the truth surface, the true outward normal there is flipped inward, and an
exact frictional force-closure test is run with mu = tan(parameters.half_angle_deg) (10 deg, the
pipeline's default, if the file lacks it): inscribed linearised cones of --cone-edges edges,
primitive wrenches (f, (x - c) x f / L) with the file's torque_reference {center, length} (else
the truth's centre and radius), force closure iff the origin is strictly inside their 6-D convex
hull (every qhull facet offset < -1e-9 after scaling).  A grasp "holds" if it is force closure on
the truth.  The same test on the file's own positions/normals is reported as a consistency check
of this implementation against fcgrasp's.

Fields of grasps.json relied on: format ("fcgrasp.grasps/1" or "/2"), parameters.half_angle_deg,
torque_reference.center/.length (optional), grasps[i].positions (4 x [x,y,z], metres, the
input's frame: the camera frame for depth frames and organised PCDs), grasps[i].normals (inward
unit, only for the consistency column), grasps[i].epsilon (reported), grasps[i].object (format
/2, for the mOSD grasp-to-object mapping), objects[j] (format /2; if an entry has "label",
"pixel_value" or "value", that is its value in objects.png, else its "id" is).
"""
import argparse
import math
import os
import sys

import numpy as np
from scipy.spatial import ConvexHull, cKDTree

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import rf_common as rf  # noqa: E402

DEFAULT_HALF_ANGLE_DEG = 10.0  # grasp/force_closure.hpp ForceClosureParams, PlanParams default
REST_DISTANCE = 0.01  # m: "rests on a real surface"
IOU_MATCH = 0.8


# --------------------------------------------------------------------------------------------
# Exact force-closure test (independent of fcgrasp's LP implementation)
# --------------------------------------------------------------------------------------------


def cone_edges(n_inward, mu, m):
    """m unit edge directions of the cone inscribed in the friction cone about n (edges on it)."""
    n = n_inward / np.linalg.norm(n_inward)
    a = np.array([1.0, 0.0, 0.0]) if abs(n[0]) < 0.9 else np.array([0.0, 1.0, 0.0])
    t1 = np.cross(n, a)
    t1 /= np.linalg.norm(t1)
    t2 = np.cross(n, t1)
    phi = 2.0 * np.pi * np.arange(m) / m
    d = n[None, :] + mu * (np.cos(phi)[:, None] * t1 + np.sin(phi)[:, None] * t2)
    return d / np.linalg.norm(d, axis=1, keepdims=True)


def primitive_wrenches(positions, normals_inward, mu, center, length, m=16):
    W = []
    for p, n in zip(positions, normals_inward):
        F = cone_edges(np.asarray(n, float), mu, m)
        T = np.cross(np.asarray(p, float) - center, F) / length
        W.append(np.hstack([F, T]))
    return np.vstack(W)


def force_closure(positions, normals_inward, mu, center, length, m=16, tol=1e-9):
    """(is force closure, margin) with margin = distance of the origin to the hull's nearest
    facet (> 0 inside; a Ferrari-Canny-like epsilon in this wrench scaling), or (False, 0.0)
    when the wrenches do not span 6-D."""
    W = primitive_wrenches(positions, normals_inward, mu, center, length, m)
    if np.linalg.matrix_rank(W, tol=1e-10) < 6:
        return False, 0.0
    try:
        hull = ConvexHull(W)
    except Exception:  # qhull refuses a (numerically) flat set: not full-dimensional
        return False, 0.0
    offsets = hull.equations[:, -1]  # normal . x + offset <= 0 inside; origin gives `offset`
    margin = float(-offsets.max())
    return margin > tol, margin


# --------------------------------------------------------------------------------------------
# Truth surfaces
# --------------------------------------------------------------------------------------------


class Truth:
    """A surface with nearest(P) -> (points, distances, outward normals or None)."""

    def __init__(self, path, data_dir, doc=None):
        doc = rf.load_json(path) if doc is None else doc
        self.path, self.kind = path, doc.get("format", "")
        if self.kind.startswith("fcgrasp.truth.pose"):
            V, F = rf.read_ply_mesh(os.path.join(data_dir, doc["model"]))
            T = np.array(doc["T_camera_model"])
            Vc = (V * doc.get("model_units_to_m", 1.0)) @ T[:3, :3].T + T[:3, 3]
            self.mesh = rf.TriMesh(Vc, F)
            self.center = Vc.mean(axis=0)
            self.radius = float(np.linalg.norm(Vc - self.center, axis=1).max())
            self.name = os.path.splitext(os.path.basename(doc["model"]))[0] + " (posed mesh)"
            if not doc.get("accepted", True):
                print("warning: %s was not accepted by its generator" % path, file=sys.stderr)
        elif self.kind.startswith("fcgrasp.truth.cuboid"):
            self.box = rf.Cuboid(doc["center"], doc["axes"], doc["dims"])
            self.center = np.array(doc["center"], float)
            self.radius = float(0.5 * np.linalg.norm(doc["dims"]))
            self.name = "cuboid %s mm" % "x".join("%.0f" % (1e3 * d) for d in doc["dims"])
        elif self.kind.startswith("fcgrasp.truth.points"):
            self.points = np.array(doc["points"], float)
            self.tree = cKDTree(self.points)
            self.center = self.points.mean(axis=0)
            self.radius = float(np.linalg.norm(self.points - self.center, axis=1).max())
            self.name = "seen points (%d)" % len(self.points)
        else:
            raise SystemExit("%s: unknown truth format %r" % (path, self.kind))

    @property
    def has_normals(self):
        return not hasattr(self, "points")

    def nearest(self, P):
        P = np.atleast_2d(np.asarray(P, float))
        if hasattr(self, "mesh"):
            Q, d, N, _ = self.mesh.nearest(P)
            return Q, d, N
        if hasattr(self, "box"):
            return self.box.nearest(P)
        d, i = self.tree.query(P)
        return self.points[i], d, None


# --------------------------------------------------------------------------------------------
# Grasps vs truth
# --------------------------------------------------------------------------------------------


def half_angle_of(doc):
    p = doc.get("parameters", {}) or {}
    if isinstance(p.get("half_angle_deg"), (int, float)):
        return float(p["half_angle_deg"]), "parameters.half_angle_deg"
    if isinstance(p.get("mu"), (int, float)):
        return math.degrees(math.atan(p["mu"])), "parameters.mu"
    return DEFAULT_HALF_ANGLE_DEG, "default (absent from the file)"


def eval_grasps(doc, truth, surfaces, top, cone_m):
    half, half_src = half_angle_of(doc)
    mu = math.tan(math.radians(half))
    tr = doc.get("torque_reference")
    if tr and "center" in tr and "length" in tr:
        center, length, tr_src = np.array(tr["center"], float), float(tr["length"]), "file"
    else:
        center, length, tr_src = truth.center, truth.radius, "truth centre/radius"
    grasps = doc.get("grasps", [])
    rows = []
    for k, g in enumerate(grasps[:top]):
        X = np.array(g["positions"], float)
        Q, d, N = truth.nearest(X)
        fc_truth, margin = force_closure(Q, -N, mu, center, length, cone_m)
        fc_file = None
        if "normals" in g:
            fc_file, _ = force_closure(X, np.array(g["normals"], float), mu, center, length,
                                       cone_m)
            n_file = np.array(g["normals"], float)
            n_file /= np.linalg.norm(n_file, axis=1, keepdims=True)
            ang = np.degrees(np.arccos(np.clip(np.einsum("ij,ij->i", n_file, -N), -1, 1)))
        else:
            ang = np.full(4, np.nan)
        rows.append(dict(rank=k, epsilon=g.get("epsilon"), object=g.get("object"),
                         fc_file=fc_file, holds=bool(fc_truth), truth_margin=margin,
                         dist_median=float(np.median(d)), dist_max=float(d.max()),
                         normal_err_deg_max=float(np.nanmax(ang)),
                         normal_err_deg_median=float(np.nanmedian(ang))))
    # rests on a real surface: every contact of every written grasp within REST_DISTANCE of
    # the union of the truth surfaces
    all_surf = [truth] + surfaces
    rest_ok, worst = 0, []
    for g in grasps:
        X = np.array(g["positions"], float)
        d = np.min(np.stack([s.nearest(X)[1] for s in all_surf]), axis=0)
        worst.append(float(d.max()))
        rest_ok += int(d.max() <= REST_DISTANCE)
    dists = [truth.nearest(np.array(g["positions"], float))[1] for g in grasps[:top]]
    dists = np.concatenate(dists) if dists else np.zeros(0)
    summary = dict(format=doc.get("format"), half_angle_deg=half, half_angle_source=half_src,
                   mu=mu, cone_edges=cone_m, torque_reference=tr_src,
                   truth=truth.name, truth_file=truth.path,
                   surfaces=[s.path for s in all_surf],
                   num_grasps=len(grasps), evaluated=len(rows),
                   holds=sum(r["holds"] for r in rows),
                   file_fc=sum(bool(r["fc_file"]) for r in rows),
                   contact_dist_median=float(np.median(dists)) if len(dists) else None,
                   contact_dist_max=float(dists.max()) if len(dists) else None,
                   rests_on_surface=rest_ok, rest_distance=REST_DISTANCE,
                   worst_rest_distance=max(worst) if worst else None)
    return summary, rows


def print_grasp_table(summary, rows):
    print("truth: %s  (%s)" % (summary["truth"], summary["truth_file"]))
    print("mu = tan(%.3g deg) = %.4f [%s], %d cone edges, torque reference: %s\n"
          % (summary["half_angle_deg"], summary["mu"], summary["half_angle_source"],
             summary["cone_edges"], summary["torque_reference"]))
    print("| rank | epsilon (file) | FC on file normals | holds on truth | truth margin | "
          "contact dist median / max (mm) | normal error median / max (deg) |")
    print("|---:|---:|:---:|:---:|---:|---:|---:|")
    for r in rows:
        eps = "%.4g" % r["epsilon"] if isinstance(r["epsilon"], (int, float)) else "-"
        ff = "-" if r["fc_file"] is None else ("yes" if r["fc_file"] else "no")
        print("| %d | %s | %s | %s | %.4f | %.2f / %.2f | %.1f / %.1f |"
              % (r["rank"], eps, ff, "**yes**" if r["holds"] else "no", r["truth_margin"],
                 1e3 * r["dist_median"], 1e3 * r["dist_max"], r["normal_err_deg_median"],
                 r["normal_err_deg_max"]))
    s = summary
    print("\n| measure | value |\n|---|---|")
    print("| grasps in file | %d |" % s["num_grasps"])
    print("| top grasps holding on the truth | %d / %d |" % (s["holds"], s["evaluated"]))
    print("| top grasps FC on their own file normals | %d / %d |" % (s["file_fc"], s["evaluated"]))
    if s["contact_dist_median"] is not None:
        print("| contact distance to truth, median / max | %.2f / %.2f mm |"
              % (1e3 * s["contact_dist_median"], 1e3 * s["contact_dist_max"]))
    print("| grasps resting on a real surface (all 4 contacts <= %.0f mm) | %d / %d |"
          % (1e3 * s["rest_distance"], s["rests_on_surface"], s["num_grasps"]))
    if s["worst_rest_distance"] is not None:
        print("| worst contact distance to any surface | %.2f mm |" % (1e3 * s["worst_rest_distance"]))


# --------------------------------------------------------------------------------------------
# mOSD segmentation
# --------------------------------------------------------------------------------------------


def object_pixel_values(doc):
    """grasp `object` id -> value in objects.png (see the module doc)."""
    mapping = {}
    for o in doc.get("objects", []) or []:
        if not isinstance(o, dict) or "id" not in o:
            continue
        v = next((o[k] for k in ("label", "pixel_value", "value") if k in o), o["id"])
        mapping[o["id"]] = v
    return mapping


def eval_mosd(scene, objects_png, doc):
    fields, w, h = rf.read_pcd(scene)
    label = fields["label"].astype(np.int64).reshape(h, w)
    valid = np.isfinite(fields["z"]).reshape(h, w)
    pred = rf.read_image(objects_png).astype(np.int64)
    if pred.ndim == 3:
        pred = pred[..., 0]
    if pred.shape != (h, w):
        raise SystemExit("%s is %s, the scene is %dx%d" % (objects_png, pred.shape[::-1], w, h))
    gt_obj = np.where(label >= 10, label // 10, 0)
    gt_ids = sorted(int(i) for i in np.unique(gt_obj[valid]) if i > 0)
    pr_ids = sorted(int(i) for i in np.unique(pred[valid]) if i > 0)
    iou = np.zeros((len(gt_ids), len(pr_ids)))
    for a, g in enumerate(gt_ids):
        G = valid & (gt_obj == g)
        for b, p in enumerate(pr_ids):
            P = valid & (pred == p)
            iou[a, b] = (G & P).sum() / max((G | P).sum(), 1)
    from scipy.optimize import linear_sum_assignment
    match = {}
    if iou.size:
        ra, cb = linear_sum_assignment(-iou)
        for a, b in zip(ra, cb):
            if iou[a, b] >= IOU_MATCH:
                match[pr_ids[b]] = gt_ids[a]
    rows = []
    for a, g in enumerate(gt_ids):
        b = int(np.argmax(iou[a])) if len(pr_ids) else -1
        rows.append(dict(object=g, pixels=int((valid & (gt_obj == g)).sum()),
                         best_pred=pr_ids[b] if b >= 0 else None,
                         best_iou=float(iou[a, b]) if b >= 0 else 0.0,
                         matched=next((p for p, gg in match.items() if gg == g), None),
                         grasps=0))
    unmatched_grasps, note = 0, None
    if doc is not None:
        mapping = object_pixel_values(doc)
        ids = [g.get("object") for g in doc.get("grasps", [])]
        if not mapping and ids and min(i for i in ids if i is not None) == 0 and 0 not in pr_ids:
            mapping = {i: i + 1 for i in set(ids) if i is not None}  # 0-based ids, 0 = no object
            note = "grasp object ids look 0-based; mapped id -> id + 1 in objects.png"
        for i in ids:
            v = mapping.get(i, i)
            g = match.get(v)
            if g is None:
                unmatched_grasps += 1
            else:
                next(r for r in rows if r["object"] == g)["grasps"] += 1
    summary = dict(scene=scene, objects_png=objects_png, labelled_objects=len(gt_ids),
                   predicted_objects=len(pr_ids), matched=len(match), iou_threshold=IOU_MATCH,
                   iou_matrix=iou.round(4).tolist(), predicted_ids=pr_ids,
                   grasps_on_unmatched=unmatched_grasps if doc is not None else None, note=note,
                   objects_with_grasps=sum(r["grasps"] > 0 for r in rows) if doc else None)
    return summary, rows


def print_mosd_table(summary, rows, with_grasps):
    print("scene: %s, prediction: %s\n" % (summary["scene"], summary["objects_png"]))
    head = "| labelled object | pixels | best predicted | best IoU | matched (IoU >= %.1f) |" % (
        summary["iou_threshold"])
    print(head + (" grasps |" if with_grasps else ""))
    print("|---:|---:|---:|---:|:---:|" + ("---:|" if with_grasps else ""))
    for r in rows:
        line = "| %d | %d | %s | %.3f | %s |" % (r["object"], r["pixels"], r["best_pred"],
                                                r["best_iou"], r["matched"] or "no")
        print(line + (" %d |" % r["grasps"] if with_grasps else ""))
    print("\nmatched %d / %d labelled objects (%d predicted)"
          % (summary["matched"], summary["labelled_objects"], summary["predicted_objects"]))
    if with_grasps:
        print("labelled objects with grasps: %d; grasps on no matched object: %d"
              % (summary["objects_with_grasps"], summary["grasps_on_unmatched"]))
    if summary.get("note"):
        print("note:", summary["note"])


# --------------------------------------------------------------------------------------------
# Self-test
# --------------------------------------------------------------------------------------------


def lp_force_closure(positions, normals_inward, mu, center, length, m=16):
    """Independent check by linear programming (as fcgrasp's exact test): force closure iff
    rank 6 and max t with W^T lam = 0, sum lam = 1, lam_j >= t is > 0."""
    from scipy.optimize import linprog
    W = primitive_wrenches(positions, normals_inward, mu, center, length, m)
    if np.linalg.matrix_rank(W, tol=1e-10) < 6:
        return False
    n = len(W)
    A_eq = np.vstack([np.hstack([W.T, np.zeros((6, 1))]), np.r_[np.ones(n), 0.0][None, :]])
    b_eq = np.r_[np.zeros(6), 1.0]
    A_ub = np.hstack([-np.eye(n), np.ones((n, 1))])
    r = linprog(np.r_[np.zeros(n), -1.0], A_ub=A_ub, b_ub=np.zeros(n), A_eq=A_eq, b_eq=b_eq,
                bounds=[(0, None)] * n + [(None, None)], method="highs")
    return bool(r.status == 0 and -r.fun > 1e-9)


def self_test(data_dir):
    ok = True

    def check(cond, what):
        nonlocal ok
        print(("PASS " if cond else "FAIL ") + what)
        ok &= bool(cond)

    mu = math.tan(math.radians(DEFAULT_HALF_ANGLE_DEG))
    box = rf.Cuboid([0.1, -0.05, 0.9], np.eye(3)[[1, 2, 0]], [0.24, 0.16, 0.08])
    L = box.R  # rows: axes
    c, h = box.c, box.h

    def on_face(axis, sign, s, t):
        """A point on face (axis, sign) at fractions s, t of the two other half-extents."""
        o = [a for a in range(3) if a != axis]
        loc = np.zeros(3)
        loc[axis] = sign * h[axis]
        loc[o[0]], loc[o[1]] = s * h[o[0]], t * h[o[1]]
        return c + loc @ L

    # 1) two skew antipodal pairs (on the +-axis0 and on the +-axis1 faces): force closure
    good = [on_face(0, +1, 0.3, 0.2), on_face(0, -1, 0.3, 0.2),
            on_face(1, +1, -0.3, -0.4), on_face(1, -1, -0.3, -0.4)]
    # 2) all four contacts on one face: normals all equal, nothing pushes back
    flat = [on_face(2, +1, s, t) for s, t in ((-.5, -.5), (.5, -.5), (.5, .5), (-.5, .5))]
    # 3) two contacts on each of two adjacent faces: no force along +axis0 or +axis1
    adjacent = [on_face(0, +1, 0.3, 0.2), on_face(0, +1, -0.3, -0.2),
                on_face(1, +1, -0.3, -0.4), on_face(1, +1, 0.3, 0.4)]
    ref_c, ref_l = box.c, float(np.linalg.norm(box.h))
    for name, pts, want in (("box: two skew antipodal pairs are force closure", good, True),
                            ("box: 4 contacts on one face are not", flat, False),
                            ("box: 2 + 2 contacts on two adjacent faces are not", adjacent, False)):
        Q, d, N = box.nearest(np.array(pts))
        fc, margin = force_closure(Q, -N, mu, ref_c, ref_l)
        check(fc == want and d.max() < 1e-12, "%s (margin %.4f)" % (name, margin))
    # nearest point and normal of the cuboid from outside and from inside (axis0 = world y,
    # half-size 0.12)
    Q, d, N = box.nearest(np.array([c + [0, 0.2, 0], c + [0, 0.11, 0.001]]))
    check(np.isclose(d[0], 0.08) and np.allclose(N[0], [0, 1, 0]) and
          np.allclose(Q[0], c + [0, 0.12, 0]), "cuboid: outside query, face point and normal")
    check(np.isclose(d[1], 0.01) and np.allclose(N[1], [0, 1, 0]),
          "cuboid: inside query goes to the nearest face")
    # the hull test against an independent LP (max t: W^T lam = 0, sum lam = 1, lam >= t) on
    # seeded random 4-contact grasps on the box's faces
    rng = np.random.default_rng(0)
    agree, n_fc, trials = 0, 0, 200
    for _ in range(trials):
        pts = [on_face(int(rng.integers(3)), int(rng.choice([-1, 1])), *rng.uniform(-0.9, 0.9, 2))
               for _ in range(4)]
        Q, d, N = box.nearest(np.array(pts))
        fc = force_closure(Q, -N, mu, ref_c, ref_l)[0]
        agree += int(fc == lp_force_closure(Q, -N, mu, ref_c, ref_l))
        n_fc += int(fc)
    check(agree == trials and 0 < n_fc < trials,
          "hull test == LP test on %d random box grasps (%d force closure)" % (trials, n_fc))
    Q, d, N = box.nearest(np.array(good))
    check(force_closure(Q, -N, mu, ref_c, ref_l, m=8)[0] and
          force_closure(Q, -N, mu, ref_c, ref_l, m=32)[0], "hull test stable in cone edges")
    # the whole grasp evaluation on a synthetic document: the good and the one-face grasps,
    # each contact 2 mm off the surface along its outward normal
    truth = Truth("<synthetic cuboid>", data_dir,
                  {"format": "fcgrasp.truth.cuboid/1", "center": box.c.tolist(),
                   "axes": box.R.tolist(), "dims": (2 * box.h).tolist()})
    gl = []
    for pts in (good, flat):
        Q, d, N = box.nearest(np.array(pts))
        gl.append({"positions": (Q + 0.002 * N).tolist(), "normals": (-N).tolist(),
                   "epsilon": 0.1})
    # a third grasp 5 cm off the box: it does not rest on the surface
    gl.append({"positions": (np.array(good) + [0, 0, 0.05]).tolist(), "normals": gl[0]["normals"]})
    doc = {"format": "fcgrasp.grasps/1", "parameters": {"half_angle_deg": 10.0},
           "torque_reference": {"center": box.c.tolist(), "length": 0.1}, "grasps": gl}
    s, rows = eval_grasps(doc, truth, [], 10, 16)
    check([r["holds"] for r in rows][:2] == [True, False] and
          np.isclose(rows[0]["dist_max"], 0.002) and s["rests_on_surface"] == 2 and
          np.isclose(s["mu"], math.tan(math.radians(10))) and s["torque_reference"] == "file",
          "grasp evaluation on a synthetic document (holds, distances, rests on surface)")
    # a regular tetrahedron's face centres with inward normals: force closure
    T = np.array([[1, 1, 1], [1, -1, -1], [-1, 1, -1], [-1, -1, 1]], float)
    faces = [[1, 2, 3], [0, 2, 3], [0, 1, 3], [0, 1, 2]]
    Pt = np.array([T[f].mean(axis=0) for f in faces])
    Nt = np.array([-(T[f].mean(axis=0)) / np.linalg.norm(T[f].mean(axis=0)) for f in faces])
    check(force_closure(Pt, Nt, mu, np.zeros(3), 2.0)[0], "tetrahedron face centres: FC")
    # mesh query: a unit cube mesh, nearest points and normals
    V = np.array([[x, y, z] for x in (0, 1) for y in (0, 1) for z in (0, 1)], float)
    F = np.array([[0, 1, 3], [0, 3, 2], [4, 6, 7], [4, 7, 5], [0, 4, 5], [0, 5, 1],
                  [2, 3, 7], [2, 7, 6], [0, 2, 6], [0, 6, 4], [1, 5, 7], [1, 7, 3]])
    m = rf.TriMesh(V, F)
    if np.mean([(m.centroids[i] - 0.5) @ m.face_normals[i] for i in range(12)]) < 0:
        m = rf.TriMesh(V, F[:, ::-1])
    Q, d, N, _ = m.nearest(np.array([[0.5, 0.5, 2.0], [0.3, 0.4, 0.1], [2, 2, 2]]))
    check(np.allclose(Q[0], [0.5, 0.5, 1]) and np.allclose(N[0], [0, 0, 1]) and
          np.isclose(d[1], 0.1) and np.allclose(N[1], [0, 0, -1]) and
          np.allclose(Q[2], [1, 1, 1]) and np.isclose(d[2], math.sqrt(3)) and
          np.allclose(N[2], np.ones(3) / math.sqrt(3)), "mesh: nearest point, face/vertex normals")
    # PCD reader vs the label histogram in pcl_mosd_table_scenes/SOURCE.md
    p = os.path.join(data_dir, "pcl_mosd_table_scenes", "test0.pcd")
    if os.path.exists(p):
        fields, w, hh = rf.read_pcd(p)
        u, n = np.unique(fields["label"], return_counts=True)
        hist = dict(zip(u.tolist(), n.tolist()))
        check(hist == {0: 118002, 1: 162732, 20: 16630, 30: 9836} and (w, hh) == (640, 480) and
              int(np.isfinite(fields["z"]).sum()) == 189198,
              "PCD binary_compressed (LZF) reader: test0.pcd label histogram %s" % hist)
    else:
        print("SKIP PCD reader test (%s absent)" % p)
    # LZF: a literal run and an overlapping back reference
    check(rf.lzf_decompress(bytes([2]) + b"abc" + bytes([(3 << 5) | 0, 2]), 8) == b"abcabcab",
          "LZF back reference with overlap")
    # mOSD evaluation on the truth itself: the labels as the prediction must match all objects
    if os.path.exists(p):
        import tempfile
        from PIL import Image
        fields, w, hh = rf.read_pcd(p)
        lab = fields["label"].astype(np.int64).reshape(hh, w)
        img = np.where(lab >= 10, lab // 10 + 5, 0).astype(np.uint16)
        with tempfile.TemporaryDirectory() as td:
            f = os.path.join(td, "objects.png")
            Image.fromarray(img).save(f)
            doc = {"grasps": [{"object": 7}, {"object": 7}, {"object": 8}, {"object": 99}]}
            s, rows = eval_mosd(p, f, doc)
        check(s["matched"] == 2 and [r["grasps"] for r in rows] == [2, 1] and
              s["grasps_on_unmatched"] == 1, "mOSD: labels as prediction match 2/2, grasps mapped")
    print("self-test", "passed" if ok else "FAILED")
    return 0 if ok else 1


# --------------------------------------------------------------------------------------------


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0],
                                 formatter_class=argparse.RawDescriptionHelpFormatter,
                                 epilog=__doc__.split("\n", 2)[2])
    ap.add_argument("--grasps", help="fcgrasp's grasps.json")
    ap.add_argument("--truth", help="truth JSON (pose, cuboid) the contacts are moved onto")
    ap.add_argument("--surface", action="append", default=[],
                    help="extra truth surface(s) for the 'rests on a real surface' check")
    ap.add_argument("--data", default="/work/shared/data", help="data root (for the duck mesh)")
    ap.add_argument("--top", type=int, default=10)
    ap.add_argument("--object", default="auto",
                    help="for a document of several objects: the object whose grasps are "
                         "evaluated (an id, 'auto' = the one on the truth, 'all')")
    ap.add_argument("--cone-edges", type=int, default=16)
    ap.add_argument("--mosd", help="mOSD scene .pcd with the label field")
    ap.add_argument("--objects", help="fcgrasp's objects.png (16-bit labels, 0 = none)")
    ap.add_argument("--json", help="also write the results here")
    ap.add_argument("--self-test", action="store_true")
    a = ap.parse_args()
    if a.self_test:
        return self_test(a.data)
    doc = rf.load_json(a.grasps) if a.grasps else None
    if doc is not None and not str(doc.get("format", "")).startswith("fcgrasp.grasps/"):
        raise SystemExit("%s: not a fcgrasp.grasps file" % a.grasps)
    out = {}
    if a.mosd:
        if not a.objects:
            raise SystemExit("--mosd needs --objects objects.png")
        s, rows = eval_mosd(a.mosd, a.objects, doc)
        print_mosd_table(s, rows, doc is not None)
        out["segmentation"] = dict(summary=s, objects=rows)
    if a.truth:
        if doc is None:
            raise SystemExit("--truth needs --grasps")
        truth = Truth(a.truth, a.data)
        surfaces = [Truth(p, a.data) for p in a.surface]
        s, rows = eval_grasps(doc, truth, surfaces, a.top, a.cone_edges)
        # A document of several objects (fcgrasp.grasps/2) ranks each object's grasps apart: the
        # top grasps are the truth's object's (the object whose centroid is nearest the truth's
        # centre, within its radius + 3 cm), with its own torque reference; "rests on a real
        # surface" stays over every grasp written.
        if doc.get("objects") and a.object != "all":
            if a.object == "auto":
                best, pick = None, None
                for o in doc["objects"]:
                    if "centroid" not in o:
                        continue
                    dist = float(np.linalg.norm(np.array(o["centroid"], float) - truth.center))
                    if dist <= truth.radius + 0.03 and (best is None or dist < best):
                        best, pick = dist, o
            else:
                pick = next((o for o in doc["objects"] if str(o["id"]) == a.object), None)
            sub = dict(doc, grasps=[g for g in doc["grasps"]
                                    if pick is not None and g.get("object") == pick["id"]])
            if pick is not None and pick.get("torque_reference"):
                sub["torque_reference"] = pick["torque_reference"]
            s_obj, rows = eval_grasps(sub, truth, surfaces, a.top, a.cone_edges)
            for key in ("rests_on_surface", "worst_rest_distance", "num_grasps"):
                s_obj["all_" + key] = s[key]
            s_obj["object"] = None if pick is None else pick["id"]
            s = s_obj
            print("object on the truth: %s (%d of its grasps; %d grasps in the file)" %
                  (s["object"], s["num_grasps"], s["all_num_grasps"]))
        if a.mosd:
            print()
        print_grasp_table(s, rows)
        out["grasps"] = dict(summary=s, top=rows)
    if not a.mosd and not a.truth:
        ap.error("give --truth (with --grasps), --mosd (with --objects) or --self-test")
    if a.json:
        rf.dump_json(a.json, out)
    return 0


if __name__ == "__main__":
    sys.exit(main())
