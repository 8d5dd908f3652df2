source: {type: torus, count: 200}
output: [out]
