source: {type: torus, count: 200}
stages:
  - voxel_downsample: {leafsize: 0.01}
