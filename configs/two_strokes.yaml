# More than one stroke (paper section 6): two lateral lines on one surface,
# each seeding and orienting its own part. On the front of the sphere (z > 0)
# a line runs along the equator; on the back (z < 0) a meridian runs from
# south to north. The scales near each line follow it; the direction field
# blends the two across the sides.
#   build/scales run configs/two_strokes.yaml --report build/two_strokes.json
mesh: builtin:sphere
mesh_params: {radius: 1.0, subdivisions: 4}
lateral_lines:
  - polyline: [[-0.7071, 0, 0.7071], [-0.3827, 0, 0.9239], [0, 0, 1], [0.3827, 0, 0.9239], [0.7071, 0, 0.7071]]
  - polyline: [[0, -0.7071, -0.7071], [0, -0.3827, -0.9239], [0, 0, -1], [0, 0.3827, -0.9239], [0, 0.7071, -0.7071]]
scales: {gamma: 0.15, alpha: 0.0}
proxies:
  lateral: builtin:spike
  other: builtin:plate
output: {path: ../build/two_strokes.ply}
