fx: 0
fy: 525
cx: 1.5
cy: 1
