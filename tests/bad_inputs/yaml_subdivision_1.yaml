source: {type: torus, count: 200}
grasp:
  subdivision: 1
