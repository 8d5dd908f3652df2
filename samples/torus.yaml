# The paper's first object (Fig. 8, Table I): a torus, R = 2r, 1200 points sampled by area with
# exact inward normals, grasped with the paper's parameters.
source: { type: torus, major_radius: 0.1, minor_radius: 0.05, count: 1200, seed: 1 }
grasp: { half_angle_deg: 10, depth: 4, subdivision: 10, samples_per_cell: 8, output_grasps: 100 }
output: { dir: ../out/torus }
