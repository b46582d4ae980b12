# Paper Table 2: bounded orientation, angles in [-30, 30] degrees (paper Eq. 20).
name: table2
mechanism:
  preset: paper33
grid:
  x: [-3, 3]
  y: [-3, 3]
  z: [0, 2]
  alpha: [-30, 30]
  beta: [-30, 30]
  gamma: [-30, 30]
  n: 21
output: results/table2
