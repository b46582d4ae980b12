# A quick end-to-end run (well under a minute): a coarse 6-D grid with bounded orientation.
name: quick
mechanism:
  preset: paper33                      # the paper's symmetric 3-3 (Eq. 15)
  leg_limits: [0.917823, 2.134458]     # paper Eq. 16
grid:
  x: [-3, 3]
  y: [-3, 3]
  z: [0, 2]
  alpha: [-30, 30]                     # degrees
  beta: [-30, 30]
  gamma: [-30, 30]
  n: 11
output: results/quick
