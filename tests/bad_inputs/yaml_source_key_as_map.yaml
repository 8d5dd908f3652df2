source:
  type: torus
  ? {count: 1}
  : 200
