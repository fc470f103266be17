# kiss-icp on every shared log, beside dead reckoning: with the wheel odometry as its guess
# (the default), with its own constant-velocity guess, and with kiss-icp's shipped settings
# (100 m range, voxel = range / 100). kiss-icp is deterministic: the seeds repeat the same run.
# Figures in docs/kiss-icp.md come from:  slamkit run data/experiments/kiss-icp.yaml
name: kiss-icp
output: results/kiss-icp
seeds: [0, 1, 2]
workers: 2
datasets: [intel, aces, fhw, freiburg-101, edmonton, freiburg-079]
backends:
  - {name: odometry}
  - {name: kiss-icp}
  - {name: kiss-icp, label: kiss-icp-cv, params: {initial_guess: constant_velocity}}
  - {name: kiss-icp, label: kiss-icp-own, params: {max_range: 100.0, voxel_size: null}}
