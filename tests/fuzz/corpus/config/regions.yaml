mesh: builtin:saddle
mesh_params: {size: 2.0, curvature: 3.0, resolution: 64}
growth_region: {kind: box, min: [-1, -2, -3], max: [1, 2, 3]}
lateral_line:
  polyline: [[-0.9, 0, 2.43], [0, 0, 0], [0.9, 0, 2.43]]
resolve: {enabled: false, max_rounds: 8, height_factor: 0.75}
validation: {self_intersections: full}
#--set
growth_region.kind=half_space
growth_region.point=[0, 0, 0]
growth_region.normal=[0, -1, 0]
