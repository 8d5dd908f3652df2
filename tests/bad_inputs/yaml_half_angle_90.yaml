source: {type: torus, count: 200}
grasp:
  half_angle_deg: 90
