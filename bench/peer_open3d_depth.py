#!/usr/bin/env python3
"""peer_open3d_depth: the depth-frame steps of samples/kinect_depth.yaml written plainly with
Open3D 0.16, a speed peer for fcgrasp and bench/peer_pcl_depth (scripts/bench_depth_peers.sh).

    peer_open3d_depth.py DEPTH.png [--fx 525] [--fy 525] [--cx 320] [--cy 240]
                         [--depth-scale 0.001] [--min 0.3] [--max 1.5] [--runs 1]

Open3D's read_image reads PNG and JPEG only, so a TIFF frame must be converted first (losslessly:
`peer_pcl_depth FRAME.tiff --write-png FRAME.png`). Each run: read_image,
PointCloud.create_from_depth_image (depth_trunc = --max), crop z >= --min, segment_plane
(0.01 m, 3 points, 1000 iterations) with the inliers removed, voxel_down_sample (4 mm),
cluster_dbscan (eps 2 cm, min_points 1, which is Euclidean clustering) with the largest cluster
kept, estimate_normals (20 nearest) and orient_normals_towards_camera_location (the origin).
One JSON line per run on stdout, with the same keys as peer_pcl_depth. The first run of a fresh
process is cold; later runs are warm.

A benchmark peer only: nothing in the build or the tests needs Open3D
(Debian: apt-get install python3-open3d).
"""
import argparse
import json
import resource
import sys
import time

try:
    import numpy as np
    import open3d as o3d
except ImportError as e:
    sys.exit(f"peer_open3d_depth: error: {e}; install Open3D (apt-get install python3-open3d)")


def parse_args():
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("depth", help="16-bit depth image (PNG), one reading per pixel")
    p.add_argument("--fx", type=float, default=525.0, help="focal length x (pixels)")
    p.add_argument("--fy", type=float, default=525.0, help="focal length y (pixels)")
    p.add_argument("--cx", type=float, default=320.0, help="principal point x (pixels)")
    p.add_argument("--cy", type=float, default=240.0, help="principal point y (pixels)")
    p.add_argument("--depth-scale", type=float, default=0.001, help="metres per depth unit")
    p.add_argument("--min", type=float, default=0.3, help="nearest z kept (m)")
    p.add_argument("--max", type=float, default=1.5, help="farthest z kept (m)")
    p.add_argument("--runs", type=int, default=1, help="runs in this process (the first is cold)")
    a = p.parse_args()
    if a.fx <= 0 or a.fy <= 0:
        p.error("--fx and --fy must be > 0")
    if a.depth_scale <= 0:
        p.error(f"--depth-scale = {a.depth_scale} must be > 0")
    if not a.min < a.max:
        p.error("--min must be < --max")
    if a.runs < 1:
        p.error(f"--runs = {a.runs} must be >= 1")
    return a


def run_once(a):
    steps = []  # (name, seconds, points after the step)

    t = time.perf_counter()
    depth = o3d.io.read_image(a.depth)
    if depth.is_empty():
        raise RuntimeError(f"{a.depth}: cannot read the image (Open3D reads PNG and JPEG)")
    height, width = np.asarray(depth).shape[:2]
    steps.append(("read", time.perf_counter() - t, width * height))

    t = time.perf_counter()
    intrinsic = o3d.camera.PinholeCameraIntrinsic(width, height, a.fx, a.fy, a.cx, a.cy)
    # Open3D's depth_scale is depth units per metre; depth_trunc drops z beyond --max.
    cloud = o3d.geometry.PointCloud.create_from_depth_image(
        depth, intrinsic, depth_scale=1.0 / a.depth_scale, depth_trunc=a.max)
    steps.append(("back_project", time.perf_counter() - t, len(cloud.points)))

    t = time.perf_counter()
    z = np.asarray(cloud.points)[:, 2]
    cloud = cloud.select_by_index(np.flatnonzero(z >= a.min))
    steps.append(("passthrough", time.perf_counter() - t, len(cloud.points)))

    t = time.perf_counter()
    _, inliers = cloud.segment_plane(distance_threshold=0.01, ransac_n=3, num_iterations=1000)
    cloud = cloud.select_by_index(inliers, invert=True)
    steps.append(("plane", time.perf_counter() - t, len(cloud.points)))

    t = time.perf_counter()
    cloud = cloud.voxel_down_sample(0.004)
    steps.append(("voxel", time.perf_counter() - t, len(cloud.points)))

    t = time.perf_counter()
    labels = np.asarray(cloud.cluster_dbscan(eps=0.02, min_points=1))
    kept = labels[labels >= 0]
    if kept.size:
        largest = np.argmax(np.bincount(kept))
        cloud = cloud.select_by_index(np.flatnonzero(labels == largest))
    else:
        cloud = o3d.geometry.PointCloud()
    steps.append(("cluster", time.perf_counter() - t, len(cloud.points)))

    t = time.perf_counter()
    if len(cloud.points):
        cloud.estimate_normals(search_param=o3d.geometry.KDTreeSearchParamKNN(knn=20))
        cloud.orient_normals_towards_camera_location(camera_location=np.zeros(3))
    steps.append(("normals", time.perf_counter() - t, len(cloud.normals)))
    return steps


def main():
    a = parse_args()
    o3d.utility.set_verbosity_level(o3d.utility.VerbosityLevel.Error)
    for run in range(1, a.runs + 1):
        try:
            steps = run_once(a)
        except RuntimeError as e:
            sys.exit(f"peer_open3d_depth: error: {e}")
        line = {
            "peer": "open3d",
            "run": run,
            "seconds": {name: s for name, s, _ in steps},
            "total_seconds": sum(s for _, s, _ in steps),
            "points": {name: n for name, _, n in steps},
            "peak_rss_kb": resource.getrusage(resource.RUSAGE_SELF).ru_maxrss,
        }
        print(json.dumps(line), flush=True)


if __name__ == "__main__":
    main()
