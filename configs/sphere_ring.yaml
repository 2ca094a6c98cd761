# Paper Fig. 11: a sphere covered with the genus-1 `ring` proxy. Geometry
# replacement, not displacement: every scale adds a handle, so the output's
# genus equals the number of scales (Euler characteristic 2 - 2 N).
#   build/scales run configs/sphere_ring.yaml --report build/sphere_ring.json
mesh: builtin:sphere
mesh_params: {radius: 1.0, subdivisions: 4}
lateral_line:
  polyline: [[0, -1, 0], [0.7071, -0.7071, 0], [1, 0, 0], [0.7071, 0.7071, 0], [0, 1, 0]]
scales: {gamma: 0.3, alpha: 0.0}
proxies:
  lateral: builtin:ring
  other: builtin:ring
output: {path: ../build/sphere_ring.ply}
