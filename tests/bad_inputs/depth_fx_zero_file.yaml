source: {type: depth, depth: depth_zero.png, intrinsics: intrinsics_fx_zero.yaml}
