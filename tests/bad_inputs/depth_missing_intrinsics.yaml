source:
  type: depth
  depth: depth_zero.png
