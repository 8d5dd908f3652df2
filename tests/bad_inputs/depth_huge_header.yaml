source: {type: depth, depth: depth_huge_header.png, intrinsics: {fx: 525, fy: 525, cx: 1.5, cy: 1}}
