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
  polyline: [[-4.0, -24, -156.8], [-5.0, -20, -155.5], [-6.0, -16, -154.0], [-6.5, -12, -152.0],
             [-6.5, -8, -150.5], [-6.0, -4, -149.6], [-5.0, 0, -149.0], [-4.5, 4, -149.0],
             [-4.0, 8, -148.6], [-3.5, 12, -148.5], [-3.0, 16, -150.0], [-3.0, 20, -151.8]]
scales: {gamma: 1.14, alpha: 0.0}
proxies:
  lateral: builtin:plate
  other: builtin:plate
  safety_height: 0.05
output: {path: ../build/fish.ply}
