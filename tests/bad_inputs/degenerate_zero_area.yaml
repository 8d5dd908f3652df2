source: {type: mesh, path: degenerate_zero_area.obj}
