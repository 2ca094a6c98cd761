mesh: meshes/spot_forehead.ply
growth_region: {kind: vertex_mask, property: mask, threshold: 0.5}
lateral_line: {file: meshes/fish.obj}
scales:
  gamma: 0.1
  sizing: {kind: vertex_attribute, property: size}
