source: {type: torus, count: 200}
stages:
  - voxel: {leaf_size: 0.01}
