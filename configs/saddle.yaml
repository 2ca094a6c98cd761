# Paper Fig. 12, the failure case of section 5: "we do not explicitly detect
# intersections between scales ... some scales may protrude into adjacent
# regions especially in the presence of high amounts of negative curvature with
# respect to the size of the scale". The built-in saddle z = 3 (x^2 - y^2) on
# [-1, 1]^2 is strongly curved against scales of spacing gamma = 0.4 (the
# principal radii at the centre, 1 / (2 k) = 0.17, are less than half of it),
# and every scale is a tall spike: where the surface bends up on both sides
# (along x) the neighbours' spikes lean into each other.
#   build/scales run configs/saddle.yaml --report build/saddle.json
# The report's "intersections" section shows what the per-scale detection found
# before resolution and how it was resolved (graph/resolve_intersections.h):
# 317 intersecting face pairs in 5 pairs of neighbouring scales (8 scales), all
# scale against scale; 3 rounds of lowering (heights x 0.75 per round, the lowest scales at
# 0.42 of their height) leave none, with no scale taken back to the surface.
# The whole-mesh CGAL check (--set validation.self_intersections=full) agrees:
# 317 with --set resolve.enabled=false, 0 with the default.
mesh: builtin:saddle
mesh_params: {size: 2.0, curvature: 3.0, resolution: 64}
lateral_line:
  polyline: [[-0.9, 0, 2.43], [-0.45, 0, 0.6075], [0, 0, 0], [0.45, 0, 0.6075], [0.9, 0, 2.43]]
scales: {gamma: 0.4, alpha: 0.0}
proxies:
  lateral: builtin:spike
  other: builtin:spike
resolve: {enabled: true, max_rounds: 8, height_factor: 0.75}
validation: {self_intersections: neighbours}
output: {path: ../build/saddle.ply}
