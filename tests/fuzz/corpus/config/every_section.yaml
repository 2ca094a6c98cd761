mesh: meshes/fish.obj
growth_region:
  kind: vertex_color
  file: meshes/alligator_back.ply
  color: [255, 0, 10]
  tolerance: 0.2
  invert: yes
lateral_lines:
  - file: proxies/spike.obj
  - stroke: [[10, 20], [300, 400.5]]
    camera: {eye: [0, 0, 4], target: [0, 0, 0], up: [0, 1, 0], fov_y: 40, width: 640, height: 480}
scales: {gamma: 0.05, alpha: 0.3}
proxies:
  lateral: builtin:spine_long
  other: proxies/plate.obj
  safety_height: 0.02
  fit_iterations: 7
  stitch_shrink: 0.9
field: {site_iterations: 50, surface_iterations: 60, tolerance: 1e-5}
cvt: {iterations: 12, tolerance: 1e-3, edge_length: 0.5}
output: {path: out/result.obj, subdivision_levels: 2}
max_failed_fraction: 0.5
threads: 3
seed: 18446744073709551615
