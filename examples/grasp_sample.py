#!/usr/bin/env python3
"""Grasp a sample and plot it: the duck mesh sampled to 600 points, its best grasps found and
ranked, the best drawn with its four contacts, inward normals and equilibrium forces.

    PYTHONPATH=build/python python3 examples/grasp_sample.py [--out duck_grasp.png]
"""
import argparse
import pathlib

import matplotlib

matplotlib.use("Agg")  # a file, no window (set MPLBACKEND to show one instead)
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

import fcgrasp  # noqa: E402

ROOT = pathlib.Path(__file__).resolve().parents[1]

parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
parser.add_argument("--out", default="duck_grasp.png", help="the picture to write")
args = parser.parse_args()

# %% Points with inward normals (here from a mesh; a depth image: fcgrasp.run(...)).
cloud = fcgrasp.load_mesh(ROOT / "samples" / "duck.ply", units="mm", count=600)
print(cloud, "extent (m):", np.ptp(cloud.positions, axis=0))

# %% The search: keyword arguments are the grasp: keys of a pipeline config.
result = fcgrasp.grasp(cloud, half_angle_deg=10, depth=4, output_grasps=10)
print(result, "best epsilon:", result.epsilon[0], "origins:", list(result.origin[:5]))
assert fcgrasp.verify(result).all()  # every grasp passes the exact force-closure test

# %% Plot the best grasp.
fig = plt.figure(figsize=(6, 6))
ax = fig.add_subplot(projection="3d")
p = cloud.positions
ax.scatter(p[:, 0], p[:, 1], p[:, 2], s=2, c="0.7")
x, n, f = result.positions[0], result.normals[0], result.forces[0]
ax.scatter(x[:, 0], x[:, 1], x[:, 2], s=60, c="crimson")
scale = 0.25 * np.ptp(p, axis=0).max()
ax.quiver(*x.T, *(scale * n).T, color="crimson", label="inward normal")
ax.quiver(*x.T, *(4 * scale * f).T, color="navy", label="equilibrium force")
if result.has_concurrency_point[0]:
    ax.scatter(*result.concurrency_points[0], marker="x", s=80, c="k", label="concurrency point")
ax.set_title(f"best of {result.stats['num_grasps']} grasps, epsilon = {result.epsilon[0]:.4f}")
ax.legend(loc="lower left")
fig.savefig(args.out, dpi=100)
print("wrote", args.out)
