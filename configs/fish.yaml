# Paper Fig. 2: a fish covered with ~3,300 plate scales, fins left bare.
#   build/scales run configs/fish.yaml            -> build/fish.ply (+ --report build/fish.json)
# The growth region is the painted body (meshes/fish_body.faces: the faces of
# fish.obj that are not fins); the lateral line runs along the fish's side
# from behind the head to the tail. gamma is chosen so that hexagonal cells
# of spacing gamma cover the body's area (4,343 units^2) with ~3,300 scales.
mesh: meshes/fish.obj
growth_region:
  kind: face_list
  file: meshes/fish_body.faces
lateral_line:
  polyline: [[20, -22, -165.3], [20, -18, -164.4], [20, -14, -162.9], [20, -10, -161.4],
             [20, -6, -159.9], [20, -2, -158.4], [20, 2, -156.8], [20, 6, -155.3],
             [20, 10, -154.1], [20, 14, -154.1], [20, 18, -153.9], [20, 22, -154.2]]
scales: {gamma: 1.14, alpha: 0.0}
proxies:
  lateral: builtin:plate
  other: builtin:plate
  safety_height: 0.05
output: {path: ../build/fish.ply}
