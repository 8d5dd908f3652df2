source: {type: pcd, path: degenerate_nan_points.pcd, normals: inward}
grasp: {depth: 2}
