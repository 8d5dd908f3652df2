source:
  type: depth
  intrinsics: {fx: 525, fy: 525, cx: 1.5, cy: 1}
  frames:
    - {depth: depth_zero.png, pose: [0, 0, 0, 0, 0, 0, 1]}
    - {depth: depth_zero.png, pose: [0, 0, 0, 0, 0, 0, 1]}
    - {depth: {file: depth_zero.png}, pose: [0, 0, 0, 0, 0, 0, 1]}
