# Paper section 6: scales that change size. The alligator outline
# (meshes/alligator.obj, a flat open mesh in z = 0, 1000 x 176 units, snout at
# x = 0, tail tip at x = 1000, seen from the side: legs at y = 0, the back at
# y = 140 .. 175) with a lateral line along its back from head to tail (spike
# proxies on it, plates elsewhere). The sizing field goes linearly along the
# line from 1.0 at the head to 0.35 at the tail, so the spacing goes from gamma
# to 0.35 gamma and scale areas shrink about (1 / 0.35)^2 = 8x head to tail.
#   build/scales run configs/graded_lizard.yaml --report build/graded_lizard.json
# Sites: a hexagonal packing of spacing gamma f over the 85,810 units^2 needs
# area * mean(1/f^2) / (sqrt(3)/2 gamma^2), mean(1/f^2) = 1 / (1 * 0.35) = 2.86
# for f linear in the line parameter: ~1,100 scales at gamma 16.
mesh: meshes/alligator.obj
lateral_line:   # ~16 units (one gamma) below the dorsal contour; the middle of the thin tail
  polyline: [[12, 124, 0], [60, 132, 0], [100, 136, 0], [150, 143, 0], [200, 155, 0], [300, 157, 0],
             [400, 156, 0], [500, 147, 0], [600, 144, 0], [700, 136, 0], [800, 126, 0], [900, 112, 0],
             [950, 105, 0], [988, 98, 0]]
scales:
  gamma: 16
  alpha: 0.0
  sizing:
    kind: lateral_distance
    from: 1.0
    to: 0.35
    min: 0.1
    max: 10
proxies:
  lateral: builtin:spike
  other: builtin:plate
  safety_height: 0.05
output: {path: ../build/graded_lizard.ply}
