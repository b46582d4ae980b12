# Paper Table 1: position workspace at fixed orientation (0, 0, 0), 3-D grid (docs/model.md 6-7).
name: table1
mechanism:
  preset: paper33
grid:
  x: [-3, 3]
  y: [-3, 3]
  z: [0, 2]
  orientation: [0, 0, 0]               # degrees
  n: 201
output: results/table1
