# The 1 kB file claiming 10 million points, through the pipeline's scan loader.
source: {type: pcd, path: pcd_ten_million_binary.pcd}
