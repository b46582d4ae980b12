# A design study: 1,000 semi-regular 6-6 hexapods (docs/sweeps.md), a Latin-hypercube sample
# over five design parameters, each analysed on Table 2's grid at n = 16 (paper Eq. 20).
# Run it with `sgpgrid sweep configs/sweep_semiregular.yaml` (a few minutes on two cores).
name: sweep_semiregular
base:                                   # a run config, as configs/semiregular.yaml
  mechanism:
    family: semi_regular
    base_radius: 1.0
    platform_radius: 0.6
    base_half_angle: 10                 # degrees
    platform_half_angle: 20             # degrees
    leg_min: 0.917823
    stroke: 1.216635
  grid:
    x: [-3, 3]
    y: [-3, 3]
    z: [0, 2]
    alpha: [-30, 30]
    beta: [-30, 30]
    gamma: [-30, 30]
    n: 16
parameters:                             # config key: the interval the sample draws from
  mechanism.base_radius: {bounds: [0.8, 1.4]}
  mechanism.platform_radius: {bounds: [0.4, 0.9]}
  mechanism.base_half_angle: {bounds: [2, 30]}
  mechanism.platform_half_angle: {bounds: [2, 30]}
  mechanism.stroke: {bounds: [0.9, 1.5]}
sample: {method: lhs, count: 1000, seed: 0}
output: results/sweep_semiregular
