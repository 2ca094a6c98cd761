#--set
mesh=builtin:cylinder
lateral_line.polyline=[[0,0,1],[0,1,1]]
