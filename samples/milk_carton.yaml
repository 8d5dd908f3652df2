# A real single-view scan of a milk carton from PCL's test data (already segmented, two faces
# visible). Normals are oriented away from the sensor (PCD VIEWPOINT at the origin). One view
# shows one side of the carton; complete_symmetry infers the other side from its best symmetry
# (`fcgrasp run --no-complete` leaves it out: then no grasp, and why).
# The scan is in the camera frame: the identity pose puts the sensor at the origin.
source: { type: pcd, path: pcl_scans/milk.pcd, pose: [0, 0, 0, 0, 0, 0, 1] }
stages:
  - voxel_downsample: { leaf_size: 0.004 }
  - statistical_outlier_removal: { k: 16, std_mul: 2.0 }
  - estimate_normals: { k: 16 }
  - orient_normals: { method: viewpoint }
  - complete_symmetry: {}
  - sample: { count: 1000, method: random, seed: 1 }
grasp: { half_angle_deg: 10, depth: 4, subdivision: 10, samples_per_cell: 8, output_grasps: 100 }
output: { dir: ../out/milk_carton }
