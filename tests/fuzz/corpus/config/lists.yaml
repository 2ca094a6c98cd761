mesh: builtin:sphere
lateral_lines:
  - polyline: [[0, 0, 1], [0, 1, 1]]
  - polyline: [[1, 0, 1], [1, 1, 1]]
#--set
scales.gamma=1
lateral_lines.1.polyline=[[5,5,5],[6,6,6]]
lateral_line.polyline.2=[1, 1, 1]
scales..gamma=1
mesh.radius=1
