# A real Kinect depth frame from PCL's grabber tests (a laptop and a tissue box on the floor,
# 640x480, millimetres): range cut, floor removed, the objects on the floor found, and the tissue box
# picked by its pixel (column 428, row 246; `fcgrasp run FRAME --pick-pixel 428,246` does the
# same). The laptop is wider than a hand (segment_objects' max_extent). A single view shows one
# side of the object; complete_symmetry infers the other side from the object's best mirror
# or rotational symmetry (`fcgrasp run --no-complete` leaves it out: then no grasp, and why).
source: { type: depth, depth: ../tests/data/kinect_depth/frame_20121214T142255.814212_depth.tiff,
          intrinsics: { fx: 525, fy: 525, cx: 320, cy: 240 }, depth_scale: 0.001 }
stages:
  - depth_range: { min: 0.3, max: 1.5 }
  - remove_plane: { distance: 0.01 }
  - voxel_downsample: { leaf_size: 0.004 }
  - segment_objects: { pick: pixel, pixel: [428, 246] }
  - estimate_normals: { k: 20 }
  - orient_normals: { method: viewpoint }
  - complete_symmetry: {}
  - sample: { count: 1200, method: random, seed: 1 }
grasp: { half_angle_deg: 10, depth: 4, subdivision: 10, samples_per_cell: 8, output_grasps: 100 }
output: { dir: ../out/kinect_depth }
