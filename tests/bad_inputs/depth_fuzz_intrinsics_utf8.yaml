# Found by fuzz_depth: invalid UTF-8 in an intrinsics value made the error message itself throw (exit 1).
source: {type: depth, depth: depth_zero.png, intrinsics: fuzz_depth_intrinsics_invalid_utf8.yaml}
