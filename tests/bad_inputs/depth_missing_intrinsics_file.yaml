source: {type: depth, depth: depth_zero.png, intrinsics: no_such_camera.yaml}
