source: {type: torus, count: 200}
grasp:
  depth: four
