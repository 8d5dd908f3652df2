# Every pixel 0 (no return): 12 holes, no point.
source: {type: depth, depth: depth_zero.png, intrinsics: {fx: 525, fy: 525, cx: 1.5, cy: 1}}
stages:
  - estimate_normals: {k: 8}
  - orient_normals: {method: viewpoint}
