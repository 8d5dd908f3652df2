#!/usr/bin/python3
"""Ground-truth pose of the LineMOD duck in the real LM-O Kinect frame, by registration.

    truth_lmo_duck.py --data /work/shared/data --out bench/truths/lmo_duck_pose.json

The frame (linemod/lmo_kinect_frame) ships no object pose, so we register the duck model
(linemod/duck.ply, mm -> m) to the duck's seen points:

1. seen points: yellow pixels (colour threshold, largest blob in the duck's window, eroded by
   2 px because Kinect depth edges bleed into the background), back-projected with cam_K, minus
   points within 8 mm of the table plane (seeded RANSAC on the window without the yellow blob)
   and points more than 6 cm from the blob's median depth (the watering-can nozzle touches the
   duck's back).
2. global search: every rotation of a deterministic super-Fibonacci set (Alexa, CVPR 2022) is
   scored.  The translation puts the centroid of the model's camera-facing points on the seen
   centroid; the score is the mean truncated (1 cm) distance of the seen points to the model.
   This is exhaustive over rotations, so no RANSAC luck is involved.
3. local: the best candidates get a coarse-to-fine point-to-plane ICP of the SEEN points onto a
   dense area-weighted sample of the mesh (open3d), and the best by final inlier RMSE (ties by
   fitness) is kept.
4. checks: exact point-to-mesh distances of the seen points, and a ray-cast render of the posed
   mesh compared with the depth image (silhouette IoU with the yellow blob, depth agreement,
   and "free-space" violations: pixels where the depth sees farther than the posed model's
   surface, which a correct pose cannot produce except at blurred edges).

Accepted only if the final inlier RMSE <= 2.5 mm.  All sampling is seeded; the result is
deterministic.
"""
import argparse
import os
import sys

import numpy as np
from scipy import ndimage
from scipy.spatial import cKDTree

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import rf_common as rf  # noqa: E402

WINDOW = (320, 420, 285, 365)  # u0, u1, v0, v1 around the duck (brief: x 339-393, y 303-343)
TABLE_WINDOW = (260, 480, 250, 430)
SEED = 0
INLIER_DISTANCE = 0.005  # m, final ICP correspondence distance (inliers for RMSE and fitness)
MAX_RMSE = 0.0025  # m, acceptance threshold


def super_fibonacci_rotations(n):
    """n near-uniform unit quaternions (w, x, y, z) with no randomness (Alexa 2022)."""
    phi = np.sqrt(2.0)
    psi = 1.533751168755204288118041
    s = np.arange(n) + 0.5
    r = np.sqrt(s / n)
    R = np.sqrt(1.0 - s / n)
    alpha = 2.0 * np.pi * s / phi
    beta = 2.0 * np.pi * s / psi
    q = np.stack([r * np.sin(alpha), r * np.cos(alpha), R * np.sin(beta), R * np.cos(beta)], 1)
    return q


def quat_to_matrix(q):
    w, x, y, z = q[:, 0], q[:, 1], q[:, 2], q[:, 3]
    return np.stack([
        np.stack([1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y)], -1),
        np.stack([2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x)], -1),
        np.stack([2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y)], -1)], 1)


def sample_mesh(V, F, n, rng):
    """Area-weighted surface sample with face normals (outward: the mesh winding is outward)."""
    A, B, C = V[F[:, 0]], V[F[:, 1]], V[F[:, 2]]
    cr = np.cross(B - A, C - A)
    area = 0.5 * np.linalg.norm(cr, axis=1)
    fi = rng.choice(len(F), size=n, p=area / area.sum())
    r1, r2 = rng.random(n), rng.random(n)
    s1 = np.sqrt(r1)
    P = (1 - s1)[:, None] * A[fi] + (s1 * (1 - r2))[:, None] * B[fi] + (s1 * r2)[:, None] * C[fi]
    N = cr[fi] / np.linalg.norm(cr[fi], axis=1, keepdims=True)
    return P, N


def seen_points(data):
    d = os.path.join(data, "linemod", "lmo_kinect_frame")
    K = np.array(rf.load_json(os.path.join(d, "camera.json"))["cam_K"]).reshape(3, 3)
    fx, fy, cx, cy = K[0, 0], K[1, 1], K[0, 2], K[1, 2]
    depth = rf.read_image(os.path.join(d, "depth.png")).astype(np.float64) / 1000.0
    rgb = rf.read_image(os.path.join(d, "rgb.png"))[:, :, :3].astype(np.int64)
    P = rf.backproject(depth, fx, fy, cx, cy)
    R, G, B = rgb[..., 0], rgb[..., 1], rgb[..., 2]
    yellow = (R > 120) & (G > 110) & (B < 0.55 * G) & (np.abs(R - G) < 70)
    u0, u1, v0, v1 = WINDOW
    win = np.zeros_like(yellow)
    win[v0:v1, u0:u1] = True
    lab, n = ndimage.label(yellow & win)
    sizes = ndimage.sum(np.ones_like(lab), lab, index=np.arange(1, n + 1))
    blob = lab == (1 + int(np.argmax(sizes)))
    blob = ndimage.binary_closing(blob, iterations=2)  # fill the eye / specular holes
    core = ndimage.binary_erosion(blob, iterations=2)
    # table plane from the window around the duck, without the (dilated) yellow blob
    tu0, tu1, tv0, tv1 = TABLE_WINDOW
    tw = np.zeros_like(yellow)
    tw[tv0:tv1, tu0:tu1] = True
    tmask = tw & ~ndimage.binary_dilation(blob, iterations=6) & (depth > 0)
    plane, _ = rf.fit_plane_ransac(P[tmask], 0.006, iters=1000, seed=SEED)
    if plane[3] < 0:
        plane = -plane  # camera on the positive side
    height = P @ plane[:3] + plane[3]
    zmed = np.median(depth[core & (depth > 0)])
    keep = core & (depth > 0) & (np.abs(depth - zmed) < 0.06) & (height > 0.008)
    return dict(points=P[keep], mask=keep, blob=blob, depth=depth, K=K, plane=plane,
                P=P, height=height)


def global_search(S, Mp, Mn, n_rot, rng):
    """Score every rotation of a super-Fibonacci set; return candidate poses, best first."""
    view = S.mean(axis=0) / np.linalg.norm(S.mean(axis=0))  # camera -> object direction
    Rs = quat_to_matrix(super_fibonacci_rotations(n_rot))  # camera_R_model
    sub = rng.choice(len(Mp), size=min(3000, len(Mp)), replace=False)
    Xs, Ns = Mp[sub], Mn[sub]
    tree = cKDTree(Mp)
    Sq = S[rng.choice(len(S), size=min(250, len(S)), replace=False)]
    sc = Sq.mean(axis=0)
    scores = np.empty(n_rot)
    trans = np.empty((n_rot, 3))
    chunk = 2000
    for c0 in range(0, n_rot, chunk):
        R = Rs[c0:c0 + chunk]
        w = np.einsum("kji,j->ki", R, view)  # R^T view, in the model frame
        vis = (Ns @ w.T) < 0  # (m, k) camera-facing model points
        cnt = np.maximum(vis.sum(axis=0), 1)
        cen = (vis.T.astype(np.float64) @ Xs) / cnt[:, None]  # model-frame centroid
        t = sc - np.einsum("kij,kj->ki", R, cen)
        trans[c0:c0 + chunk] = t
        # seen points in the model frame: R^T (s - t)
        Sm = np.einsum("kji,knj->kni", R, Sq[None, :, :] - t[:, None, :])
        d, _ = tree.query(Sm.reshape(-1, 3), k=1, distance_upper_bound=0.01)
        d = np.minimum(d, 0.01).reshape(len(R), -1)
        scores[c0:c0 + chunk] = d.mean(axis=1)
    order = np.argsort(scores, kind="stable")
    return Rs, trans, scores, order


def icp_refine(S, Mp, Mn, T_cm0, stages=slice(None)):
    """Coarse-to-fine point-to-plane ICP of the seen points onto the model; T_camera_model."""
    import open3d as o3d
    reg = o3d.pipelines.registration
    src = o3d.geometry.PointCloud(o3d.utility.Vector3dVector(S))
    tgt = o3d.geometry.PointCloud(o3d.utility.Vector3dVector(Mp))
    tgt.normals = o3d.utility.Vector3dVector(Mn)
    T = np.linalg.inv(T_cm0)  # model_from_camera: moves the seen points onto the model
    for dist, iters in ((0.015, 30), (0.008, 30), (INLIER_DISTANCE, 50))[stages]:
        r = reg.registration_icp(src, tgt, dist, T, reg.TransformationEstimationPointToPlane(),
                                 reg.ICPConvergenceCriteria(1e-9, 1e-9, iters))
        T = r.transformation
    ev = reg.evaluate_registration(src, tgt, INLIER_DISTANCE, T)
    return np.linalg.inv(T), float(ev.inlier_rmse), float(ev.fitness)


def render_check(V, F, T_cm, seen):
    """Render the posed mesh (z-buffer) over the duck's window and compare with the depth."""
    Vc = V @ T_cm[:3, :3].T + T_cm[:3, 3]
    full = rf.render_depth(Vc, F, seen["K"], seen["depth"].shape)
    u0, u1, v0, v1 = WINDOW[0] - 20, WINDOW[1] + 20, WINDOW[2] - 20, WINDOW[3] + 20
    z_model = full[v0:v1, u0:u1]
    z_meas = seen["depth"][v0:v1, u0:u1]
    z_meas = np.where(z_meas > 0, z_meas, np.nan)
    rendered = np.isfinite(z_model)
    blob = seen["blob"][v0:v1, u0:u1]
    iou = float((rendered & blob).sum() / max((rendered | blob).sum(), 1))
    m = seen["mask"][v0:v1, u0:u1]
    dz = z_meas[m] - z_model[m]
    both = rendered & np.isfinite(z_meas)
    # free space: the sensor saw farther than the model's surface (through the model)
    through = both & (z_meas > z_model + 0.01)
    interior = ndimage.binary_erosion(rendered, iterations=3)
    return dict(silhouette_iou=iou,
                seen_pixels_rendered=float(np.isfinite(dz).mean()),
                depth_diff_median_m=float(np.nanmedian(np.abs(dz))),
                depth_diff_p90_m=float(np.nanpercentile(np.abs(dz), 90)),
                free_space_violations=float(through.sum() / max(both.sum(), 1)),
                free_space_violations_interior=float((through & interior).sum()
                                                     / max((both & interior).sum(), 1)),
                rendered_pixels=int(rendered.sum()), blob_pixels=int(blob.sum()))


def rounded(x, nd):
    if isinstance(x, float):
        return round(x, nd)
    if isinstance(x, dict):
        return {k: rounded(v, nd) for k, v in x.items()}
    if isinstance(x, (list, tuple)):
        return [rounded(v, nd) for v in x]
    return x


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--data", default="/work/shared/data")
    ap.add_argument("--out", default="bench/truths/lmo_duck_pose.json")
    ap.add_argument("--rotations", type=int, default=20000)
    ap.add_argument("--candidates", type=int, default=24,
                    help="best global candidates refined by ICP")
    a = ap.parse_args()
    rng = np.random.default_rng(SEED)

    seen = seen_points(a.data)
    S = seen["points"]
    V_mm, F = rf.read_ply_mesh(os.path.join(a.data, "linemod", "duck.ply"))
    V = V_mm / 1000.0
    Mp, Mn = sample_mesh(V, F, 60000, rng)
    print("seen points %d (median depth %.3f m), table plane [%.4f %.4f %.4f %.4f]"
          % (len(S), np.median(S[:, 2]), *seen["plane"]))

    Rs, trans, scores, order = global_search(S, Mp, Mn, a.rotations, rng)
    print("global: %d rotations, best truncated mean distances %s mm"
          % (a.rotations, np.round(1e3 * scores[order[:5]], 2).tolist()))
    # candidates: ICP onto a 15000-point subsample (fast); the winner is polished on all 60000
    sub = rng.choice(len(Mp), size=15000, replace=False)
    results = []
    for i in order[:a.candidates]:
        T0 = np.eye(4)
        T0[:3, :3], T0[:3, 3] = Rs[i], trans[i]
        T, rmse, fit = icp_refine(S, Mp[sub], Mn[sub], T0)
        results.append((fit, -rmse, int(i), T, rmse))
    # rank by fitness first (a wrong pose fits fewer points), then by RMSE
    results.sort(key=lambda r: (-round(r[0], 3), -r[1]))
    fit, _, idx, T, rmse = results[0]
    T, rmse, fit = icp_refine(S, Mp, Mn, T, stages=slice(2, 3))
    # how distinct are the runner-up solutions? (rotation angle to the best)
    alts = []
    for r in results[1:]:
        dR = r[3][:3, :3].T @ T[:3, :3]
        ang = np.degrees(np.arccos(np.clip((np.trace(dR) - 1) / 2, -1, 1)))
        alts.append((round(r[0], 3), round(1e3 * r[4], 3), round(float(ang), 1)))
    distinct = [x for x in alts if x[2] > 5.0]
    print("best after ICP: candidate %d, fitness %.3f, inlier RMSE %.3f mm" % (idx, fit, 1e3 * rmse))
    print("best distinct alternative (fitness, rmse mm, angle deg):",
          distinct[0] if distinct else "none")

    # exact distances of the seen points to the posed mesh
    mesh = rf.TriMesh(V, F)
    S_model = (S - T[:3, 3]) @ T[:3, :3]
    _, dist, nrm, _ = mesh.nearest(S_model)
    # the seen surface must face the camera: outward normal . (point - camera) < 0
    n_cam = nrm @ T[:3, :3].T
    facing = float(np.mean(np.einsum("ij,ij->i", n_cam, S) < 0))
    chk = render_check(V, F, T, seen)
    accepted = rmse <= MAX_RMSE
    centre_cam = T[:3, :3] @ V.mean(axis=0) + T[:3, 3]
    out = {
        "format": "fcgrasp.truth.pose/1",
        "source": "linemod/lmo_kinect_frame (depth.png, camera.json cam_K)",
        "model": "linemod/duck.ply",
        "model_units_to_m": 0.001,
        "units": "m",
        "generator": "scripts/real_frames/truth_lmo_duck.py",
        "T_camera_model": T.tolist(),
        "T_note": "p_camera = T[:3,:3] @ (0.001 * p_model_mm) + T[:3,3]; camera frame as the "
                  "depth back-projection (x right, y down, z forward)",
        "accepted": bool(accepted),
        "icp": {"inlier_rmse_m": rmse, "fitness": fit, "inlier_distance_m": INLIER_DISTANCE,
                "max_rmse_m": MAX_RMSE, "num_seen_points": int(len(S)),
                "method": "point-to-plane ICP (open3d) of the seen points onto an area-weighted mesh "
                          "sample, coarse to fine 15/8/5 mm (15000 points for the candidates, "
                          "then 5 mm on 60000 for the winner)"},
        "global": {"method": "exhaustive super-Fibonacci rotations, centroid of camera-facing "
                             "model points, truncated (1 cm) mean distance",
                   "rotations": a.rotations, "candidates_refined": a.candidates,
                   "best_candidate": idx,
                   "best_distinct_alternative": (
                       {"fitness": distinct[0][0], "inlier_rmse_mm": distinct[0][1],
                        "angle_to_best_deg": distinct[0][2]} if distinct else None)},
        "check": dict(seen_to_mesh_median_m=float(np.median(dist)),
                      seen_to_mesh_p90_m=float(np.percentile(dist, 90)),
                      seen_to_mesh_max_m=float(dist.max()),
                      seen_normals_facing_camera=facing, **chk),
        "model_centre_camera_m": centre_cam.tolist(),
        "table_plane": seen["plane"].tolist(),
        "seed": SEED,
    }
    # open3d's ICP sums in parallel, so reruns differ in the last bits (~1e-16); 10 decimals
    # (0.1 nm) make the written file reproducible
    rf.dump_json(a.out, rounded(out, 10))
    print("seen->mesh distance: median %.2f mm, p90 %.2f mm, max %.2f mm; facing camera %.1f%%"
          % (1e3 * np.median(dist), 1e3 * np.percentile(dist, 90), 1e3 * dist.max(), 100 * facing))
    print("render check: silhouette IoU %.3f, seen pixels rendered %.1f%%, |dz| median %.2f mm "
          "(p90 %.2f), free-space violations %.1f%% (interior %.1f%%)"
          % (chk["silhouette_iou"], 100 * chk["seen_pixels_rendered"],
             1e3 * chk["depth_diff_median_m"], 1e3 * chk["depth_diff_p90_m"],
             100 * chk["free_space_violations"], 100 * chk["free_space_violations_interior"]))
    print("model centre in camera: [%.4f %.4f %.4f] m" % tuple(centre_cam))
    print("ACCEPTED" if accepted else "REJECTED (inlier RMSE %.2f mm > %.2f mm)"
          % (1e3 * rmse, 1e3 * MAX_RMSE), "->", a.out)
    return 0 if accepted else 1


if __name__ == "__main__":
    sys.exit(main())
