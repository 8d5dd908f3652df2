# `fcgrasp batch` over the shipped samples and test data (README, "Batches"): two configs, a
# scan twice (two friction cones: the folders are milk-<hash>), a TUM depth frame with its
# intrinsics and a glob over two of the Stanford bunny's single range scans. Paths are relative
# to this folder; data files get their default pipeline with 600 points.
- ../torus.yaml
- ../milk_carton.yaml
- {path: ../pcl_scans/milk.pcd, count: 600}
- {path: ../pcl_scans/milk.pcd, count: 600, set: {grasp.half_angle_deg: 15}}
- path: ../../tests/data/open3d_rgbd/TUM_depth.png
  intrinsics: ../../tests/data/open3d_rgbd/camera_primesense.json
  depth_scale: 5000
  count: 600
- {path: "../../tests/data/bunny_scans/bun0[04]*.pcd", count: 600}
