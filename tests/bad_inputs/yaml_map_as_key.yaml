source: {type: torus, count: 200}
stages:
  - ? [a, b]
    : {}
