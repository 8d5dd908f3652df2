source: {type: depth, depth: depth_gray8.png, intrinsics: {fx: 525, fy: 525, cx: 1.5, cy: 1}}
