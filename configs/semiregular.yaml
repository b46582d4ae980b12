# A semi-regular 6-6 hexapod (docs/model.md, section 16.2) over Table 2's bounds (paper Eq. 20):
# anchor pairs on two circles, the paper's leg limits given as leg_min and stroke.
name: semiregular
mechanism:
  family: semi_regular
  base_radius: 1.0
  platform_radius: 0.6
  base_half_angle: 10       # degrees: half the separation of each base anchor pair
  platform_half_angle: 20   # degrees
  leg_min: 0.917823
  stroke: 1.216635          # leg_max = leg_min + stroke = 2.134458
grid:
  x: [-3, 3]
  y: [-3, 3]
  z: [0, 2]
  alpha: [-30, 30]
  beta: [-30, 30]
  gamma: [-30, 30]
  n: 11
output: results/semiregular
