# Paper Fig. 13: a lizard with two types of spines on its back: a long smooth
# spine on the lateral line's scales, a short serrated spine everywhere else.
#   build/scales run configs/lizard.yaml --report build/lizard.json  -> build/lizard.ply
# The lizard is alligator.obj, an open single-sheet silhouette (z = 0, 433
# boundary edges): its boundary is kept. The growth region is the band within
# 40 units of the top of the silhouette (meshes/alligator_back.ply, the same
# mesh with a `mask` vertex property); the lateral line runs 9 units below the
# top from head (x = 40) to tail (x = 980).
mesh: meshes/alligator.obj
growth_region:
  kind: vertex_mask
  file: meshes/alligator_back.ply
  property: mask
  threshold: 0.5
lateral_line:
  polyline: [[40, 134.5, 0], [87, 142.9, 0], [134, 149.9, 0], [181, 162.6, 0], [228, 166.5, 0],
             [275, 163.2, 0], [322, 165.5, 0], [369, 165.5, 0], [416, 163.9, 0], [463, 159.3, 0],
             [510, 154.5, 0], [557, 151.7, 0], [604, 153.3, 0], [651, 152.1, 0], [698, 145.6, 0],
             [745, 139.0, 0], [792, 133.5, 0], [839, 130.6, 0], [886, 122.0, 0], [933, 112.5, 0],
             [980, 104.5, 0]]
scales: {gamma: 10.0, alpha: 0.0}
proxies:
  lateral: builtin:spine_long
  other: builtin:spine_serrated
output: {path: ../build/lizard.ply}
