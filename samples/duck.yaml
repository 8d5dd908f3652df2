# The paper's second object (Fig. 9, Table II): the LineMOD duck mesh (millimetres), 1200 points
# sampled by area, inward normals from the faces' winding.
source: { type: mesh, path: duck.ply, units: mm, count: 1200, seed: 1 }
grasp: { half_angle_deg: 10, depth: 4, subdivision: 10, samples_per_cell: 8, output_grasps: 100 }
output: { dir: ../out/duck }
