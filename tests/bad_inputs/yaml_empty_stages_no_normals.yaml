# x y z only and no stage to estimate normals: the search cannot run.
source: {type: pcd, path: pcd_no_normals.pcd}
stages: []
