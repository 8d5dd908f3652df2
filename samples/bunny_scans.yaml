# The ten real Stanford bunny range scans, registered by bun.conf and fused, downsampled, with
# normals estimated and oriented by ray casting against the cloud itself (the scans do not say
# where the scanner stood), then grasped.
source: { type: pcd, conf: ../tests/data/bunny_scans/bun_pcd.conf }
stages:
  - voxel_downsample: { leaf_size: 0.003 }
  - statistical_outlier_removal: { k: 16, std_mul: 2.0 }
  - estimate_normals: { k: 16 }
  - orient_normals: { method: raycast, rays: 5 }
  - sample: { count: 1200, method: random, seed: 1 }
grasp: { half_angle_deg: 10, depth: 4, subdivision: 10, samples_per_cell: 8, output_grasps: 100 }
output: { dir: ../out/bunny_scans }
