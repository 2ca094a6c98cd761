# Paper Figs. 2 and 6, imbricate: a snake's body (the bundled bent cylinder)
# covered with keeled shingles, each anchored at its front edge, its free
# pointed rear lying over the front of the next scale along the body.
#   build/scales run configs/snake.yaml            -> build/snake.ply (+ --report build/snake.json)
# The lateral line runs the whole length of the tube along its +y side
# (axis angles 0.04 to 1.53 rad of the 90-degree bend, bend radius 8/pi), so
# that o_x, and with it every shingle's overlap, runs head to tail. The
# shingles are longer and wider than keeled_shingle's defaults (their rear
# reaches 0.6 of their length past the cell), so that about a third of the
# scaled area lies under a neighbour; alpha 0.05 interleaves the rows a little.
mesh: builtin:bent_cylinder
mesh_params: {radius: 0.5, length: 4.0, bend_angle_deg: 90, segments: 64}
lateral_line:
  polyline: [[0.0020, 0.5, 0.1018], [0.0273, 0.5, 0.3715], [0.0810, 0.5, 0.6371], [0.1626, 0.5, 0.8954],
             [0.2712, 0.5, 1.1435], [0.4055, 0.5, 1.3788], [0.5641, 0.5, 1.5984], [0.7451, 0.5, 1.7999],
             [0.9465, 0.5, 1.9811], [1.1660, 0.5, 2.1398], [1.4011, 0.5, 2.2744], [1.6492, 0.5, 2.3832],
             [1.9075, 0.5, 2.4650], [2.1729, 0.5, 2.5189], [2.4426, 0.5, 2.5444]]
scales: {gamma: 0.15, alpha: 0.05}
proxies:
  lateral: &snake_scale {builtin: keeled_shingle, params: {length: 2.4, overhang: 0.6, width: 0.7}}
  other: *snake_scale
output: {path: ../build/snake.ply}
