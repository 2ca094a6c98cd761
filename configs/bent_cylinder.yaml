# Paper Fig. 10: a bent cylinder with two types of scales. A short lateral
# line on one side seeds the spikes; plates grow from it over the rest of the
# tube, and their orientation follows the bend through the direction field.
#   build/scales run configs/bent_cylinder.yaml --report build/bent_cylinder.json
# The tube (radius 0.5, axis length 4, bent by 90 degrees in the xz-plane) is
# closed by its caps. The line runs along the tube's +y side, where the
# surface is y = 0.5, for axis angles 0.30 to 0.60 rad (bend radius 8/pi).
mesh: builtin:bent_cylinder
mesh_params: {radius: 0.5, length: 4.0, bend_angle_deg: 90, segments: 64}
lateral_line:
  polyline: [[0.1137, 0.5, 0.7525], [0.1544, 0.5, 0.8732], [0.2010, 0.5, 0.9916], [0.2535, 0.5, 1.1076],
             [0.3117, 0.5, 1.2208], [0.3755, 0.5, 1.3310], [0.4448, 0.5, 1.4379]]
scales: {gamma: 0.2, alpha: 0.0}
proxies:
  lateral: builtin:spike
  other: builtin:plate
output: {path: ../build/bent_cylinder.ply}
