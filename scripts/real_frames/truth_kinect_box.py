#!/usr/bin/python3
"""Ground truth for the tissue box (and, optionally, the laptop) in the real PCL Kinect frame.

    truth_kinect_box.py --data /work/shared/data --out bench/truths/kinect_box.json \
        [--laptop-out bench/truths/kinect_laptop.json]

The frame is pcl_kinect_depth_frames/frame_20121214T142255.814212.pcd (organised 640x480,
metres, camera frame; fx = fy = 525, cx = 320, cy = 240).  The box rests on the floor, so it is
modelled as a cuboid whose bottom face lies on the fitted floor plane and whose vertical axis is
the floor normal.  Only its yaw about that normal, its footprint position and its three
dimensions are estimated:

1. floor: RANSAC plane (1 cm) on the carpet rows in front of the objects, refit by least squares
   to every floor inlier of the frame; oriented so that the camera is on its positive side.
2. box: pixels more than 1.5 cm above the floor, split into pieces by 4-neighbour connectivity
   with a 1 cm 3-D gap limit (so the laptop, which touches the box in the image, separates);
   the piece holding pixel (428, 246) is the box.
3. faces: PCA normals (20 neighbours).  Top points have normals within 25 deg of the floor
   normal; side points within 25 deg of horizontal.  The yaw is the 4-fold circular mean of the
   side normals' horizontal directions (a rectangle's side normals are 90 deg apart).
4. extents: the top's height and every VISIBLE side's offset are medians of their points; a
   hidden side is placed at the top face's far boundary (its 99.5th percentile plus half a pixel
   footprint), because a camera looking down sees the whole top.  Then a robust least-squares
   refinement (soft-L1, 3 mm scale) over yaw, the visible offsets and the height, with every
   classified point's residual taken to its own face plane.
5. residual: RMS of all box points' distance to the cuboid SURFACE, also per face and with the
   mixed depth pixels (> 1 cm) trimmed.

Everything is deterministic (seeded RANSAC, no other randomness).
"""
import argparse
import os
import sys

import numpy as np
from scipy.optimize import least_squares
from scipy.sparse import coo_matrix
from scipy.sparse.csgraph import connected_components
from scipy.spatial import cKDTree

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import rf_common as rf  # noqa: E402

FRAME = "pcl_kinect_depth_frames/frame_20121214T142255.814212.pcd"
FX = FY = 525.0
CX, CY = 320.0, 240.0
BOX_PIXEL = (428, 246)  # (u, v), inside the box
LAPTOP_PIXEL = (250, 230)  # (u, v), on the laptop lid's back


def floor_plane(P, h, w):
    """RANSAC on the carpet in front of the objects, then least squares on all floor inliers."""
    S = P[330:480:2, ::2].reshape(-1, 3)
    S = S[np.isfinite(S[:, 2])]
    plane, _ = rf.fit_plane_ransac(S, 0.01, iters=500, seed=0)
    V = P.reshape(-1, 3)
    fin = np.isfinite(V[:, 2])
    d = np.full(len(V), np.nan)
    d[fin] = V[fin] @ plane[:3] + plane[3]
    inl = fin & (np.abs(np.nan_to_num(d, nan=1.0)) < 0.01)
    plane = rf.refit_plane(V[inl])
    if plane[3] < 0:  # camera (origin) on the positive side: the normal points up
        plane = -plane
    d = np.full(len(V), np.nan)
    d[fin] = V[fin] @ plane[:3] + plane[3]
    inl = fin & (np.abs(np.nan_to_num(d, nan=1.0)) < 0.01)
    rms = float(np.sqrt(np.mean(d[inl] ** 2)))
    return plane, d.reshape(h, w), int(inl.sum()), rms


def organised_components(P, fg, gap):
    """Connected components of the mask `fg` over 4-neighbours closer than `gap` in 3-D."""
    h, w = fg.shape
    idx = np.arange(h * w).reshape(h, w)
    rows, cols = [], []
    for dv, du in ((0, 1), (1, 0)):
        a, b = idx[:h - dv, :w - du], idx[dv:, du:]
        ok = fg[:h - dv, :w - du] & fg[dv:, du:]
        with np.errstate(invalid="ignore"):
            ok &= np.linalg.norm(P[:h - dv, :w - du] - P[dv:, du:], axis=2) < gap
        rows.append(a[ok])
        cols.append(b[ok])
    r, c = np.concatenate(rows), np.concatenate(cols)
    G = coo_matrix((np.ones(len(r)), (r, c)), shape=(h * w, h * w))
    _, lab = connected_components(G, directed=False)
    lab = lab.reshape(h, w)
    lab[~fg] = -1
    return lab


def pca_normals(X, k=20):
    tree = cKDTree(X)
    _, nb = tree.query(X, k=min(k, len(X)))
    Y = X[nb] - X[nb].mean(axis=1, keepdims=True)
    C = np.einsum("nki,nkj->nij", Y, Y)
    _, vec = np.linalg.eigh(C)
    N = vec[:, :, 0]
    N[np.einsum("ij,ij->i", N, X) > 0] *= -1  # towards the camera (origin)
    return N


def box_frame(up, yaw, ref):
    """Axes (rows): e1, e2 horizontal at `yaw` from the reference direction `ref`, e3 = up."""
    r2 = np.cross(up, ref)
    e1 = np.cos(yaw) * ref + np.sin(yaw) * r2
    e2 = np.cross(up, e1)
    return np.stack([e1, e2, up])


def fit_box(B, plane, pix_footprint):
    up = plane[:3]
    origin = -plane[3] * up  # floor point nearest the camera
    N = pca_normals(B)
    cos_up = N @ up
    top = cos_up > np.cos(np.radians(25))
    side = np.abs(cos_up) < np.sin(np.radians(25))
    # reference horizontal direction: the camera's x axis projected on the floor
    ref = np.array([1.0, 0.0, 0.0]) - up[0] * up
    ref /= np.linalg.norm(ref)
    r2 = np.cross(up, ref)
    phi = np.arctan2(N[side] @ r2, N[side] @ ref)
    yaw = np.angle(np.mean(np.exp(4j * phi))) / 4.0

    def local(yaw_):
        return (B - origin) @ box_frame(up, yaw_, ref).T

    L = local(yaw)
    R = box_frame(up, yaw, ref)
    # assign side points to one of the 4 side faces by their normal's direction
    face = np.full(len(B), -1)  # 0:+e1 1:-e1 2:+e2 3:-e2 4:top
    face[top] = 4
    nl = N @ R.T
    for i in np.nonzero(side)[0]:
        a = int(np.argmax(np.abs(nl[i, :2])))
        face[i] = 2 * a + (0 if nl[i, a] > 0 else 1)
    counts = [int((face == f).sum()) for f in range(5)]
    visible = [f for f in range(4) if counts[f] > 200]
    height = float(np.median(L[face == 4, 2]))

    def offsets(L_, height_):
        """Signed offsets of the 4 sides along their axes; hidden ones from the top's extent."""
        T = L_[face == 4]
        off = np.zeros(4)
        for f in range(4):
            a, s = f // 2, (1.0 if f % 2 == 0 else -1.0)
            if f in visible:
                off[f] = np.median(L_[face == f, a])
            else:
                q = np.percentile(s * T[:, a], 99.5) + 0.5 * pix_footprint
                off[f] = s * q
        return off

    off = offsets(L, height)

    # robust refinement of yaw, visible offsets and the height; each classified point is pulled
    # to its own face plane.  Hidden offsets follow the top's extent at the new yaw.
    def unpack(x):
        return x[0], x[1:1 + len(visible)], x[-1]

    def residuals(x):
        yaw_, voff, height_ = unpack(x)
        L_ = local(yaw_)
        res = [L_[face == 4, 2] - height_]
        for f, o in zip(visible, voff):
            res.append(L_[face == f, f // 2] - o)
        return np.concatenate(res)

    x0 = np.concatenate([[yaw], off[visible], [height]])
    sol = least_squares(residuals, x0, loss="soft_l1", f_scale=0.003)
    yaw, voff, height = unpack(sol.x)
    L = local(yaw)
    off = offsets(L, height)
    off[visible] = voff
    R = box_frame(up, yaw, ref)
    lo = np.array([min(off[0], off[1]), min(off[2], off[3]), 0.0])
    hi = np.array([max(off[0], off[1]), max(off[2], off[3]), height])
    centre_local = 0.5 * (lo + hi)
    dims = hi - lo
    centre = origin + centre_local @ R
    # order the axes by decreasing dimension so "length, width, height" reads naturally
    # (the vertical axis stays last: it is the floor normal by construction)
    order = np.concatenate([np.argsort(-dims[:2]), [2]])
    axes, dims = R[order].copy(), dims[order]
    sign = np.ones(3)
    if np.linalg.det(axes) < 0:  # keep a right-handed frame by flipping the middle axis
        axes[1] = -axes[1]
        sign[1] = -1.0
    # name each face by the final axis it is normal to, e.g. "-axis0" or "+axis2 (top)"
    names = {}
    for f in range(4):
        a_old, s_old = f // 2, (1.0 if f % 2 == 0 else -1.0)
        a_new = int(np.nonzero(order == a_old)[0][0])
        names[f] = "%saxis%d" % ("+" if s_old * sign[a_new] > 0 else "-", a_new)
    names[4] = "+axis2 (top)"
    return dict(centre=centre, axes=axes, dims=dims, face=face, counts=counts, visible=visible,
                yaw=yaw, normals=N, top=top, names=names)


def laptop_truth(P, H, lab, plane):
    """The laptop as its seen points (cropped from the floor), for 'rests on a surface' checks.

    The lid is seen from behind and hides the base, so only the lid (and a sliver of the hinge)
    is observed; two rectangles could not be fitted honestly, so the truth is the seen points,
    plus the lid's fitted plane for information.
    """
    u, v = LAPTOP_PIXEL
    k = lab[v, u]
    m = lab == k
    X = P[m]
    lid_plane, lid_inl = rf.fit_plane_ransac(X, 0.005, iters=500, seed=1)
    d = X @ lid_plane[:3] + lid_plane[3]
    ys, xs = np.nonzero(m)
    return dict(points=X, lid_plane=lid_plane, lid_inliers=int(lid_inl.sum()),
                lid_rms=float(np.sqrt(np.mean(d[lid_inl] ** 2))),
                bbox_px=[int(xs.min()), int(xs.max()), int(ys.min()), int(ys.max())],
                height_max=float(np.nanmax(H[m])))


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--data", default="/work/shared/data")
    ap.add_argument("--out", default="bench/truths/kinect_box.json")
    ap.add_argument("--laptop-out", default=None,
                    help="also write the laptop's seen points (default: beside --out)")
    a = ap.parse_args()
    path = os.path.join(a.data, FRAME)
    fields, w, h = rf.read_pcd(path)
    P = rf.pcd_xyz(fields).reshape(h, w, 3)

    plane, H, n_floor, floor_rms = floor_plane(P, h, w)
    with np.errstate(invalid="ignore"):
        fg = np.isfinite(H) & (H > 0.015)
    lab = organised_components(P, fg, 0.01)
    u, v = BOX_PIXEL
    m = lab == lab[v, u]
    B = P[m]
    ys, xs = np.nonzero(m)
    depth_here = float(np.median(B[:, 2]))
    pix_footprint = depth_here / FX  # one pixel's width on the surface, metres

    r = fit_box(B, plane, pix_footprint)
    box = rf.Cuboid(r["centre"], r["axes"], r["dims"])
    dist = np.abs(box.signed_distance(B))
    rms_all = float(np.sqrt(np.mean(dist ** 2)))
    trimmed = dist < 0.01
    rms_trim = float(np.sqrt(np.mean(dist[trimmed] ** 2)))
    per_face = {}
    for f in range(5):
        s = r["face"] == f
        if s.sum():
            per_face[r["names"][f]] = {"points": int(s.sum()),
                                      "rms_m": float(np.sqrt(np.mean(dist[s] ** 2)))}
    # sanity: the unconstrained top plane's tilt against the floor normal (box sits flat?)
    top_plane = rf.refit_plane(B[r["face"] == 4])
    tilt = float(np.degrees(np.arccos(min(1.0, abs(top_plane[:3] @ plane[:3])))))
    # sanity: angle between the two visible side planes (should be 90 deg)
    side_planes = [rf.refit_plane(B[r["face"] == f]) for f in r["visible"]]
    side_angle = (float(np.degrees(np.arccos(min(1.0, abs(side_planes[0][:3] @ side_planes[1][:3])))))
                  if len(side_planes) >= 2 else None)
    bottom_gap = float(plane[:3] @ (r["centre"]) + plane[3] - 0.5 * r["dims"][2])

    truth = {
        "format": "fcgrasp.truth.cuboid/1",
        "source": FRAME,
        "units": "m",
        "frame": "camera (x right, y down, z forward), as the PCD",
        "intrinsics": {"fx": FX, "fy": FY, "cx": CX, "cy": CY},
        "generator": "scripts/real_frames/truth_kinect_box.py",
        "floor_plane": plane.tolist(),
        "floor_plane_note": "a x + b y + c z + d = 0, unit normal pointing up (camera side)",
        "floor_fit": {"inliers": n_floor, "rms_m": floor_rms, "inlier_distance_m": 0.01},
        "center": r["centre"].tolist(),
        "axes": r["axes"].tolist(),
        "axes_note": "rows are unit axes; dims[i] is the full size along axes[i]; axes[2] = floor "
                     "normal (up) by construction; the bottom face lies on the floor plane",
        "dims": r["dims"].tolist(),
        "seen_points": int(len(B)),
        "seen_pixels_bbox": [int(xs.min()), int(xs.max()), int(ys.min()), int(ys.max())],
        "faces_seen_note": "points per face, classified by PCA normal (25 deg); the box is "
                           "partly occluded by the laptop lid on its +axis1 (left, long) side",
        "faces_seen": {r["names"][f]: r["counts"][f] for f in range(5)},
        "visible_sides_fitted": [r["names"][f] for f in r["visible"]],
        "residual": {"rms_all_m": rms_all, "rms_trimmed_1cm_m": rms_trim,
                     "trimmed_fraction": float(1 - trimmed.mean()),
                     "median_m": float(np.median(dist)), "per_face": per_face},
        "sanity": {"top_tilt_vs_floor_deg": tilt, "visible_sides_angle_deg": side_angle,
                   "bottom_to_floor_m": bottom_gap},
    }
    rf.dump_json(a.out, truth)

    print("floor plane  [%.5f %.5f %.5f %.5f]  inliers %d  rms %.2f mm"
          % (*plane, n_floor, 1e3 * floor_rms))
    print("box points   %d  (pixels u %d-%d, v %d-%d)" % (len(B), xs.min(), xs.max(), ys.min(),
                                                          ys.max()))
    print("faces seen   " + ", ".join("%s %d" % (r["names"][f], r["counts"][f]) for f in range(5)))
    print("centre       [%.4f %.4f %.4f] m" % tuple(r["centre"]))
    for i in range(3):
        print("axis %d       [% .4f % .4f % .4f]  dim %.1f mm" % (i, *r["axes"][i],
                                                                 1e3 * r["dims"][i]))
    print("residual     rms %.2f mm (all), %.2f mm (trimmed at 1 cm, %.1f%% removed), "
          "median %.2f mm" % (1e3 * rms_all, 1e3 * rms_trim, 100 * (1 - trimmed.mean()),
                              1e3 * np.median(dist)))
    for k, s in per_face.items():
        print("   %-9s %5d pts  rms %.2f mm" % (k, s["points"], 1e3 * s["rms_m"]))
    print("sanity       top tilt vs floor %.2f deg; visible sides at %s deg" %
          (tilt, "%.1f" % side_angle if side_angle is not None else "n/a"))
    print("wrote", a.out)

    lap_out = a.laptop_out or os.path.join(os.path.dirname(a.out) or ".", "kinect_laptop.json")
    lt = laptop_truth(P, H, lab, plane)
    lap = {
        "format": "fcgrasp.truth.points/1",
        "source": FRAME,
        "units": "m",
        "generator": "scripts/real_frames/truth_kinect_box.py",
        "note": "the laptop's SEEN points (lid back + hinge; the base is hidden behind the lid), "
                "cropped above the floor (> 1.5 cm) and split from the box by a 1 cm 3-D gap; "
                "use only for 'a contact rests on a real surface' checks",
        "floor_plane": plane.tolist(),
        "lid_plane": lt["lid_plane"].tolist(),
        "lid_plane_fit": {"inliers": lt["lid_inliers"], "rms_m": lt["lid_rms"],
                          "inlier_distance_m": 0.005},
        "seen_pixels_bbox": lt["bbox_px"],
        "num_points": int(len(lt["points"])),
        "points": np.round(lt["points"], 5).tolist(),
    }
    rf.dump_json(lap_out, lap)
    print("laptop       %d seen points (pixels u %d-%d, v %d-%d), lid plane rms %.2f mm over %d, "
          "top %.1f cm above floor" % (len(lt["points"]), *lt["bbox_px"], 1e3 * lt["lid_rms"],
                                      lt["lid_inliers"], 100 * lt["height_max"]))
    print("wrote", lap_out)


if __name__ == "__main__":
    main()
