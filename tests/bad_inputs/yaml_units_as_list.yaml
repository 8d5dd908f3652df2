source:
  type: torus
  units: [mm]
