# The duck seen by 12 posed depth cameras (rendered, see duck_depth_views/README.md), fused in the
# mesh's frame; `orient_normals: viewpoint` uses each point's own camera position.
source:
  type: depth
  intrinsics: duck_depth_views/intrinsics.json
  depth_scale: 0.001
  trajectory: duck_depth_views/trajectory.txt
  frames:
    - {depth: duck_depth_views/depth_00.png}
    - {depth: duck_depth_views/depth_01.png}
    - {depth: duck_depth_views/depth_02.png}
    - {depth: duck_depth_views/depth_03.png}
    - {depth: duck_depth_views/depth_04.png}
    - {depth: duck_depth_views/depth_05.png}
    - {depth: duck_depth_views/depth_06.png}
    - {depth: duck_depth_views/depth_07.png}
    - {depth: duck_depth_views/depth_08.png}
    - {depth: duck_depth_views/depth_09.png}
    - {depth: duck_depth_views/depth_10.png}
    - {depth: duck_depth_views/depth_11.png}
stages:
  - voxel_downsample: { leaf_size: 0.003 }
  - estimate_normals: { k: 16 }
  - orient_normals: { method: viewpoint }
  - sample: { count: 1200, method: random, seed: 1 }
grasp: { half_angle_deg: 10, depth: 4, subdivision: 10, samples_per_cell: 8, output_grasps: 100 }
output: { dir: ../out/duck_depth_views }
