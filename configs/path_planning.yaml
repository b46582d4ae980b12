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
stages: [evaluate, label, clearance, plan, assembly]
# Paper section 5.3, Eq. 21: p1 -> p2 in the positive aspect (angles in degrees).
plan:
  start: [-0.3, 1.2, 1.4, -27, 9, -9]
  goal: [-0.6, 0.6, 0.9, -9, -54, 0]
  seed: 0
  time_limit: 2.0
  objective: clearance                 # length plus the clearance penalty (the paper's cost)
# Paper section 5.4, Eqs. 23-27: from px1 to another assembly mode of its legs (px2).
assembly:
  pose: [0.30, 0.90, 0.40, -90, -45, 45]
  seed: 0
  time_limit: 1.0
