source: {type: torus, count: 200}
stages:
  - voxel_downsample: [0.01]
