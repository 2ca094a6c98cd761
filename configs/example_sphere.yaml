# A small complete run: plate scales on the built-in unit sphere, grown away
# from a lateral line along the equator. Paths are relative to this file.
#   build/scales validate configs/example_sphere.yaml
#   build/scales run configs/example_sphere.yaml
mesh: builtin:sphere
mesh_params: {radius: 1.0, subdivisions: 4}
lateral_line:
  polyline: [[0, -1, 0], [0.7071, -0.7071, 0], [1, 0, 0], [0.7071, 0.7071, 0], [0, 1, 0]]
scales: {gamma: 0.2, alpha: 0.0}
proxies:
  lateral: builtin:plate
  other: builtin:plate
  safety_height: 0.05
output: {path: ../build/example_sphere.ply, subdivision_levels: 0}
seed: 1
