# Paper Fig. 1: an artist paints the forehead of a head as the growth region,
# draws a lateral line up the middle of the forehead, and the four-pronged
# proxy grows up the forehead; one level of Loop subdivision afterwards shows
# that the result is watertight.
#   build/scales run configs/forehead.yaml --report build/forehead.json  -> build/forehead.ply
# The head is spot's (meshes/spot_forehead.ply: spot.obj with the forehead
# painted blue, see meshes/SOURCES.md). The growth region is read from the
# mesh's own vertex colours.
mesh: meshes/spot_forehead.ply
growth_region:
  kind: vertex_color
  color: [0, 0, 255]
lateral_line:
  polyline: [[0, 0.44, -0.60], [0, 0.52, -0.58], [0, 0.60, -0.55], [0, 0.68, -0.50], [0, 0.76, -0.45]]
scales: {gamma: 0.05, alpha: 0.0}
proxies:
  lateral: builtin:four_prong
  other: builtin:four_prong
output: {path: ../build/forehead.ply, subdivision_levels: 1}
