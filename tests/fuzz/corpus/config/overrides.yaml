mesh: builtin:sphere
lateral_line:
  polyline: [[0, 0, 1], [0, 1, 1]]
scales: {gamma: 0.1}
#--set
scales.gamma=0.25
scales.alpha=2
proxies.other=builtin:spike
growth_region.kind=sphere
growth_region.center=[0, 0, 1]
growth_region.radius=0.5
lateral_line.polyline=[[0,0,1],[0,1,1],[1,1,1]]
output.subdivision_levels=3
seed=42
scales.gamma=~
