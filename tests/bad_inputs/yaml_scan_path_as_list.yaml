source:
  type: pcd
  scans:
    - {path: [pcd_three_points.pcd]}
