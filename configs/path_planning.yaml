# The path-planning grid of paper Eq. 17: 21 nodes per axis, angles in [-90, 90] degrees.
name: path_planning
mechanism:
  preset: paper33
grid:
  x: [-3, 3]
  y: [-3, 3]
  z: [0, 2]
  alpha: [-90, 90]
  beta: [-90, 90]
  gamma: [-90, 90]
  n: 21
output: results/path_planning
