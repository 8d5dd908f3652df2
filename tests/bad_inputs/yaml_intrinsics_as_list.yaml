source:
  type: depth
  depth: depth_zero.png
  intrinsics: [525, 525, 1.5, 1]
