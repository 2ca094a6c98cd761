mesh: builtin:sphere
lateral_line:
  polyline: [[0, 0, 1], [0, 1, 1]]
scales:
  gamma: 0.2
  sizing: {kind: expression, expression: "1 + 0.5*x", min: 0.2, max: 5}
#--set
scales.sizing.kind=lateral_distance
scales.sizing.from=2
