"""Shared readers and geometry helpers for the real-frame ground truths and their evaluation.

Only numpy/scipy (and Pillow for images) are needed here, so that the evaluation can run where
open3d is absent.  Everything is deterministic.
"""
import json
import struct

import numpy as np

# --------------------------------------------------------------------------------------------
# PCD reading (ascii, binary, binary_compressed).  open3d reads x y z (rgb) but drops extra
# fields such as mOSD's `label`, so we decode PCD ourselves.
# --------------------------------------------------------------------------------------------


def lzf_decompress(src, out_len):
    """Pure-Python LZF (liblzf) decompression, as used by PCD binary_compressed.

    Control byte c: c < 32 -> literal run of c+1 bytes; otherwise a back reference of length
    (c >> 5) + 2 (7 means a further length byte follows) at distance ((c & 31) << 8 | next) + 1.
    """
    out = bytearray(out_len)
    ip, op, n = 0, 0, len(src)
    while ip < n:
        c = src[ip]
        ip += 1
        if c < 32:
            run = c + 1
            out[op:op + run] = src[ip:ip + run]
            ip += run
            op += run
        else:
            length = c >> 5
            if length == 7:
                length += src[ip]
                ip += 1
            length += 2
            ref = op - ((c & 31) << 8) - src[ip] - 1
            ip += 1
            if ref < 0:
                raise ValueError("corrupt LZF stream (reference before start)")
            if ref + length <= op:  # no overlap: slice copy
                out[op:op + length] = out[ref:ref + length]
            else:  # overlapping copy repeats a pattern: byte by byte
                for k in range(length):
                    out[op + k] = out[ref + k]
            op += length
    if op != out_len:
        raise ValueError("LZF output is %d bytes, header says %d" % (op, out_len))
    return bytes(out)


_PCD_TYPES = {("F", 4): "<f4", ("F", 8): "<f8", ("U", 1): "<u1", ("U", 2): "<u2",
              ("U", 4): "<u4", ("I", 1): "<i1", ("I", 2): "<i2", ("I", 4): "<i4",
              ("U", 8): "<u8", ("I", 8): "<i8"}


def read_pcd(path):
    """Return (fields: dict name -> array (N,) or (N, count), width, height).

    Organised clouds keep their row-major order, so index = v * width + u.
    """
    with open(path, "rb") as f:
        data = f.read()
    header, pos = {}, 0
    while True:
        end = data.index(b"\n", pos)
        line = data[pos:end].decode("ascii").strip()
        pos = end + 1
        if not line or line.startswith("#"):
            continue
        key, _, rest = line.partition(" ")
        header[key.upper()] = rest.split()
        if key.upper() == "DATA":
            break
    names = header["FIELDS"]
    sizes = [int(s) for s in header["SIZE"]]
    types = header["TYPE"]
    counts = [int(c) for c in header.get("COUNT", ["1"] * len(names))]
    width, height = int(header["WIDTH"][0]), int(header["HEIGHT"][0])
    npts = int(header.get("POINTS", [width * height])[0])
    dtypes = [np.dtype(_PCD_TYPES[(t, s)]) for t, s in zip(types, sizes)]
    kind = header["DATA"][0].lower()
    out = {}
    if kind == "ascii":
        rows = np.array([l.split() for l in data[pos:].decode("ascii").splitlines() if l.strip()],
                        dtype=np.float64)
        col = 0
        for nm, dt, c in zip(names, dtypes, counts):
            a = rows[:npts, col:col + c]
            out[nm] = (a[:, 0] if c == 1 else a).astype(dt)
            col += c
    elif kind == "binary":
        rec = np.dtype([(nm if nm != "_" else "_%d" % i, dt, (c,))
                        for i, (nm, dt, c) in enumerate(zip(names, dtypes, counts))])
        arr = np.frombuffer(data, dtype=rec, count=npts, offset=pos)
        for nm, c in zip(names, counts):
            out[nm] = arr[nm][:, 0] if c == 1 else arr[nm]
    elif kind == "binary_compressed":
        csize, usize = struct.unpack_from("<II", data, pos)
        raw = lzf_decompress(data[pos + 8:pos + 8 + csize], usize)
        off = 0  # field-major ("structure of arrays") layout
        for nm, dt, c in zip(names, dtypes, counts):
            nbytes = dt.itemsize * c * npts
            a = np.frombuffer(raw, dtype=dt, count=c * npts, offset=off).reshape(npts, c)
            out[nm] = a[:, 0] if c == 1 else a
            off += nbytes
    else:
        raise ValueError("unsupported PCD DATA %r" % kind)
    return out, width, height


def pcd_xyz(fields):
    return np.stack([fields["x"], fields["y"], fields["z"]], axis=1).astype(np.float64)


# --------------------------------------------------------------------------------------------
# Images, PLY meshes
# --------------------------------------------------------------------------------------------


def read_image(path):
    from PIL import Image
    im = Image.open(path)
    if im.mode in ("I;16", "I;16B", "I"):
        return np.array(im, dtype=np.uint16) if im.mode != "I" else np.array(im).astype(np.int64)
    return np.array(im)


def read_ply_mesh(path):
    """ASCII/binary-little-endian PLY with vertex x y z ... and face list -> (V (n,3), F (m,3))."""
    with open(path, "rb") as f:
        data = f.read()
    end = data.index(b"end_header") + len(b"end_header")
    end = data.index(b"\n", end) + 1
    lines = data[:end].decode("ascii").splitlines()
    fmt, elements, cur = None, [], None
    for l in lines:
        t = l.split()
        if not t:
            continue
        if t[0] == "format":
            fmt = t[1]
        elif t[0] == "element":
            cur = [t[1], int(t[2]), []]
            elements.append(cur)
        elif t[0] == "property":
            cur[2].append(t[1:])
    if fmt != "ascii":
        raise ValueError("only ASCII PLY is needed here")
    body = data[end:].decode("ascii").split("\n")
    li = 0
    V = F = None
    for name, n, props in elements:
        rows = body[li:li + n]
        li += n
        if name == "vertex":
            names = [p[-1] for p in props]
            arr = np.array([r.split() for r in rows], dtype=np.float64)
            V = arr[:, [names.index("x"), names.index("y"), names.index("z")]]
        elif name == "face":
            F = np.array([[int(x) for x in r.split()[1:4]] for r in rows], dtype=np.int64)
    return V, F


# --------------------------------------------------------------------------------------------
# Geometry
# --------------------------------------------------------------------------------------------


def backproject(depth_m, fx, fy, cx, cy):
    """Organised (H, W, 3) cloud in the camera frame; invalid depth (0) -> NaN."""
    h, w = depth_m.shape
    u, v = np.meshgrid(np.arange(w, dtype=np.float64), np.arange(h, dtype=np.float64))
    z = depth_m.astype(np.float64)
    z = np.where(z > 0, z, np.nan)
    return np.stack([(u - cx) * z / fx, (v - cy) * z / fy, z], axis=2)


def fit_plane_ransac(P, thresh, iters=2000, seed=0):
    """RANSAC plane with a least-squares refit; returns (plane [a,b,c,d] with unit normal, mask)."""
    rng = np.random.default_rng(seed)
    best_mask, best_n = None, -1
    n = len(P)
    for _ in range(iters):
        s = P[rng.choice(n, 3, replace=False)]
        nrm = np.cross(s[1] - s[0], s[2] - s[0])
        ln = np.linalg.norm(nrm)
        if ln < 1e-12:
            continue
        nrm /= ln
        d = -nrm @ s[0]
        m = np.abs(P @ nrm + d) < thresh
        c = int(m.sum())
        if c > best_n:
            best_n, best_mask = c, m
    plane = refit_plane(P[best_mask])
    mask = np.abs(P @ plane[:3] + plane[3]) < thresh
    return refit_plane(P[mask]), mask


def refit_plane(P):
    c = P.mean(axis=0)
    _, _, vt = np.linalg.svd(P - c, full_matrices=False)
    nrm = vt[2]
    return np.array([nrm[0], nrm[1], nrm[2], -nrm @ c])


def closest_points_on_triangles(P, A, B, C):
    """Closest point of each query P[i] on triangle (A[i], B[i], C[i]) (Ericson, RTCD 5.1.5).

    Vectorised over i; returns (Q (n,3), region code) where region 0 is the face interior.
    """
    ab, ac, ap = B - A, C - A, P - A
    d1 = np.einsum("ij,ij->i", ab, ap)
    d2 = np.einsum("ij,ij->i", ac, ap)
    bp = P - B
    d3 = np.einsum("ij,ij->i", ab, bp)
    d4 = np.einsum("ij,ij->i", ac, bp)
    cp = P - C
    d5 = np.einsum("ij,ij->i", ab, cp)
    d6 = np.einsum("ij,ij->i", ac, cp)
    va = d3 * d6 - d5 * d4
    vb = d5 * d2 - d1 * d6
    vc = d1 * d4 - d3 * d2
    denom = va + vb + vc
    with np.errstate(divide="ignore", invalid="ignore"):
        v = vb / denom
        w = vc / denom
        Q = A + ab * v[:, None] + ac * w[:, None]
        region = np.zeros(len(P), dtype=np.int64)
        # edges
        m = (vc <= 0) & (d1 >= 0) & (d3 <= 0)
        t = d1 / (d1 - d3)
        Q[m] = A[m] + t[m, None] * ab[m]
        region[m] = 4
        m2 = (vb <= 0) & (d2 >= 0) & (d6 <= 0)
        t = d2 / (d2 - d6)
        Q[m2] = A[m2] + t[m2, None] * ac[m2]
        region[m2] = 5
        m3 = (va <= 0) & ((d4 - d3) >= 0) & ((d5 - d6) >= 0)
        t = (d4 - d3) / ((d4 - d3) + (d5 - d6))
        Q[m3] = B[m3] + t[m3, None] * (C[m3] - B[m3])
        region[m3] = 6
    # vertices (checked last so they take precedence, as in Ericson's order)
    for mask, X, r in (((d1 <= 0) & (d2 <= 0), A, 1), ((d3 >= 0) & (d4 <= d3), B, 2),
                       ((d6 >= 0) & (d5 <= d6), C, 3)):
        Q[mask] = X[mask]
        region[mask] = r
    return Q, region


class TriMesh:
    """Triangle mesh with exact nearest-surface queries (candidate faces from a KD-tree on
    face centroids, widened until the bound is safe)."""

    def __init__(self, V, F):
        from scipy.spatial import cKDTree
        self.V = np.asarray(V, dtype=np.float64)
        self.F = np.asarray(F, dtype=np.int64)
        A, B, C = (self.V[self.F[:, k]] for k in range(3))
        self.A, self.B, self.C = A, B, C
        n = np.cross(B - A, C - A)
        self.face_area2 = np.linalg.norm(n, axis=1)
        self.face_normals = n / np.maximum(self.face_area2, 1e-300)[:, None]
        self.centroids = (A + B + C) / 3.0
        # radius of each face around its centroid: bounds |p - q| >= |p - centroid| - radius
        self.radius = np.max(np.stack([np.linalg.norm(X - self.centroids, axis=1)
                                       for X in (A, B, C)]), axis=0)
        self.rmax = float(self.radius.max())
        self.tree = cKDTree(self.centroids)
        # angle-weighted vertex normals: the pseudo-normal of Baerentzen & Aanaes gives a
        # well-defined outward normal on edges and vertices too
        self._vertex_normals()

    def _vertex_normals(self):
        V, F = self.V, self.F
        vn = np.zeros_like(V)
        for k in range(3):
            a, b, c = F[:, k], F[:, (k + 1) % 3], F[:, (k + 2) % 3]
            e1, e2 = V[b] - V[a], V[c] - V[a]
            cosang = np.einsum("ij,ij->i", e1, e2) / np.maximum(
                np.linalg.norm(e1, axis=1) * np.linalg.norm(e2, axis=1), 1e-300)
            ang = np.arccos(np.clip(cosang, -1, 1))
            np.add.at(vn, a, ang[:, None] * self.face_normals)
        self.vertex_normals = vn / np.maximum(np.linalg.norm(vn, axis=1), 1e-300)[:, None]
        # edge normals: sum of the two adjacent face normals
        edge_sum = {}
        for fi, f in enumerate(F):
            for k in range(3):
                key = (min(f[k], f[(k + 1) % 3]), max(f[k], f[(k + 1) % 3]))
                edge_sum.setdefault(key, np.zeros(3))
                edge_sum[key] = edge_sum[key] + self.face_normals[fi]
        self.edge_normals = {k: v / max(np.linalg.norm(v), 1e-300) for k, v in edge_sum.items()}

    def nearest(self, P, k0=16):
        """For each query: (closest surface point, distance, outward normal there, face id)."""
        P = np.atleast_2d(np.asarray(P, dtype=np.float64))
        n = len(P)
        Q = np.zeros((n, 3))
        dist = np.full(n, np.inf)
        face = np.full(n, -1)
        region = np.zeros(n, dtype=np.int64)
        k = min(k0, len(self.F))
        todo = np.arange(n)
        while len(todo):
            dc, idx = self.tree.query(P[todo], k=k)
            dc = dc.reshape(len(todo), -1)
            idx = idx.reshape(len(todo), -1)
            for j in range(idx.shape[1]):
                fi = idx[:, j]
                q, r = closest_points_on_triangles(P[todo], self.A[fi], self.B[fi], self.C[fi])
                d = np.linalg.norm(P[todo] - q, axis=1)
                better = d < dist[todo]
                t = todo[better]
                Q[t], dist[t], face[t], region[t] = q[better], d[better], fi[better], r[better]
            # safe iff no unseen face can be closer: unseen centroids are >= dc[:, -1] away
            safe = (dc[:, -1] - self.rmax >= dist[todo]) | (k >= len(self.F))
            todo = todo[~safe]
            k = min(k * 4, len(self.F))
        normals = self.face_normals[face].copy()
        for i in np.nonzero(region != 0)[0]:
            f = self.F[face[i]]
            r = region[i]
            if r in (1, 2, 3):
                normals[i] = self.vertex_normals[f[r - 1]]
            else:
                a, b = {4: (f[0], f[1]), 5: (f[0], f[2]), 6: (f[1], f[2])}[r]
                normals[i] = self.edge_normals[(min(a, b), max(a, b))]
        return Q, dist, normals, face


class Cuboid:
    """Solid box: centre c, orthonormal axes (rows of R), full dimensions dims."""

    def __init__(self, center, axes, dims):
        self.c = np.asarray(center, dtype=np.float64)
        self.R = np.asarray(axes, dtype=np.float64)  # (3,3) rows = unit axes
        self.h = 0.5 * np.asarray(dims, dtype=np.float64)

    def nearest(self, P):
        """Closest point on the box's surface, distance, outward normal there."""
        P = np.atleast_2d(np.asarray(P, dtype=np.float64))
        L = (P - self.c) @ self.R.T  # local coordinates
        inside = np.all(np.abs(L) <= self.h, axis=1)
        Q = np.clip(L, -self.h, self.h)
        # inside points: project onto the nearest face
        gap = self.h - np.abs(L)
        ax = np.argmin(gap, axis=1)
        for i in np.nonzero(inside)[0]:
            Q[i, ax[i]] = np.sign(L[i, ax[i]] or 1.0) * self.h[ax[i]]
        # outward normal: from the (clamped) local point to the query outside; the face normal
        # inside. On an edge/corner the outside direction is the subgradient direction.
        N = np.zeros_like(L)
        out = ~inside
        dvec = L[out] - Q[out]
        N[out] = dvec / np.maximum(np.linalg.norm(dvec, axis=1), 1e-300)[:, None]
        for i in np.nonzero(inside)[0]:
            N[i, ax[i]] = np.sign(Q[i, ax[i]])
        # exactly on the surface (distance 0 but outside mask): use the face it lies on
        zero = out & (np.linalg.norm(L - Q, axis=1) < 1e-15)
        for i in np.nonzero(zero)[0]:
            a = int(np.argmin(self.h - np.abs(Q[i])))
            N[i] = 0
            N[i, a] = np.sign(Q[i, a]) or 1.0
        dist = np.linalg.norm(L - Q, axis=1)
        return Q @ self.R + self.c, dist, N @ self.R

    def signed_distance(self, P):
        L = np.abs((np.atleast_2d(P) - self.c) @ self.R.T) - self.h
        outside = np.linalg.norm(np.maximum(L, 0), axis=1)
        inside = np.minimum(L.max(axis=1), 0)
        return outside + inside


def load_json(path):
    with open(path) as f:
        return json.load(f)


def dump_json(path, obj):
    import os
    os.makedirs(os.path.dirname(os.path.abspath(path)), exist_ok=True)
    with open(path, "w") as f:
        json.dump(obj, f, indent=1)
        f.write("\n")


def render_depth(Vc, F, K, shape):
    """Z-buffer depth image of a camera-frame mesh (pinhole K, pixel centres at integers).

    A small exact rasteriser (open3d's RaycastingScene returns no hits in the Debian 0.16
    build).  Each triangle is tested against the pixel centres in its bounding box with 2-D
    barycentrics; depth is interpolated perspective-correctly (linear in 1/z).  NaN = no hit.
    """
    h, w = shape
    z = Vc[:, 2]
    u = K[0, 0] * Vc[:, 0] / z + K[0, 2]
    v = K[1, 1] * Vc[:, 1] / z + K[1, 2]
    F = F[np.all(z[F] > 1e-6, axis=1)]
    U, Vv, Z = u[F], v[F], z[F]  # (m, 3)
    u0 = np.clip(np.ceil(U.min(1)), 0, w).astype(np.int64)
    u1 = np.clip(np.floor(U.max(1)), -1, w - 1).astype(np.int64)
    v0 = np.clip(np.ceil(Vv.min(1)), 0, h).astype(np.int64)
    v1 = np.clip(np.floor(Vv.max(1)), -1, h - 1).astype(np.int64)
    nu, nv = np.maximum(u1 - u0 + 1, 0), np.maximum(v1 - v0 + 1, 0)
    cnt = nu * nv
    tri = np.repeat(np.arange(len(F)), cnt)
    k = np.arange(cnt.sum()) - np.repeat(np.cumsum(cnt) - cnt, cnt)
    pu = u0[tri] + k % nu[tri]
    pv = v0[tri] + k // nu[tri]
    a, b, c = (np.stack([U[tri, i], Vv[tri, i]], 1) for i in range(3))
    p = np.stack([pu, pv], 1).astype(np.float64)
    den = (b[:, 1] - c[:, 1]) * (a[:, 0] - c[:, 0]) + (c[:, 0] - b[:, 0]) * (a[:, 1] - c[:, 1])
    ok = np.abs(den) > 1e-12
    den = np.where(ok, den, 1.0)
    l0 = ((b[:, 1] - c[:, 1]) * (p[:, 0] - c[:, 0]) + (c[:, 0] - b[:, 0]) * (p[:, 1] - c[:, 1])) / den
    l1 = ((c[:, 1] - a[:, 1]) * (p[:, 0] - c[:, 0]) + (a[:, 0] - c[:, 0]) * (p[:, 1] - c[:, 1])) / den
    l2 = 1.0 - l0 - l1
    eps = -1e-9
    inside = ok & (l0 >= eps) & (l1 >= eps) & (l2 >= eps)
    invz = l0 / Z[tri, 0] + l1 / Z[tri, 1] + l2 / Z[tri, 2]
    depth = np.full(h * w, np.inf)
    np.minimum.at(depth, (pv * w + pu)[inside], 1.0 / invz[inside])
    depth[~np.isfinite(depth)] = np.nan
    return depth.reshape(h, w)
