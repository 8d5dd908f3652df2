source:
  type: depth
  depth: [depth_zero.png]
  intrinsics: {fx: 525, fy: 525, cx: 1.5, cy: 1}
