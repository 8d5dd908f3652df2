# A real stereo scan of a mug on a table from PCL's test data (organised 640x480, single view):
# the table plane is found by RANSAC and removed (and kept for the reachability filter), the mug
# is the cluster nearest the table's centre, normals point away from the sensor. A single view
# shows one side of the mug; complete_symmetry infers the other side from its best symmetry
# (`fcgrasp run --no-complete` leaves it out: then no grasp, and why).
source: { type: pcd, path: pcl_scans/table_scene_mug_stereo_textured.pcd }
stages:
  - depth_range: { min: 0.3, max: 1.5 }
  - remove_plane: { distance: 0.01 }
  - voxel_downsample: { leaf_size: 0.003 }
  - select_cluster: { tolerance: 0.01, pick: largest }
  - estimate_normals: { k: 16 }
  - orient_normals: { method: viewpoint }
  - complete_symmetry: {}
  - sample: { count: 1000, method: random, seed: 1 }
grasp: { half_angle_deg: 10, depth: 4, subdivision: 10, samples_per_cell: 8, output_grasps: 100 }
output: { dir: ../out/mug_on_table }
