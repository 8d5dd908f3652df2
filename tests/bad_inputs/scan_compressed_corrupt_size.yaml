source: {type: pcd, path: pcd_compressed_corrupt_size.pcd}
