source: {type: ply, path: scan_truncated.ply}
