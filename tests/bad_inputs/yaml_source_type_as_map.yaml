source:
  type: {name: torus}
  count: 200
