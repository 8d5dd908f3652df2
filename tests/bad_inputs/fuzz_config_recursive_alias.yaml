source: {type: toruq, count: 200}
x_bomb:
  a: &a [x, x, x, x, xa, *a, *a, *a, x, x, x]
  b: &b [*a, *a, *a, *a, *a, *a, *a, *a, *a, *a]
  c: &c [*b,,b * *b, *b,g]
