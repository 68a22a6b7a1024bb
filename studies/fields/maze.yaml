# A 12x12-room maze (cosim.fields.mazes.maze_occupancy(12, 3, 1, seed=3), black = wall),
# classic Dirichlet HPF.  V is exponentially flat here (1 - V reaches ~1e-80), which is
# why the field block guides by log(1 - V); see `cosim field studies/fields/maze.yaml`.
name: maze
workspace:
  extent: [0, 49, 0, 49]
  resolution: 0.5
  start: [46.5, 46.5]
  target: [2.5, 2.5]
  map: {file: maze.png, extent: [0, 49, 0, 49], kind: occupancy}
solver: {method: dirichlet}
guidance: {mode: normalized, scale: 1.0, radius: 1.0}
