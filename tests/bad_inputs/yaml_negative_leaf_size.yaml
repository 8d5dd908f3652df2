source: {type: torus, count: 200}
stages:
  - voxel_downsample: {leaf_size: -0.01}
