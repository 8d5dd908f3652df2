source: {type: mesh, path: mesh_face_past_vertices.obj}
