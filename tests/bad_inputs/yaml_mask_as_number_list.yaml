source:
  type: depth
  depth: depth_zero.png
  mask: [1, 2]
  intrinsics: {fx: 525, fy: 525, cx: 1.5, cy: 1}
