source: {type: torus, count: 200}
colour: red
