# Tolerances of `slamkit validate`: what the installed toolkit must reproduce.
# Each backend's check runs it with its default config on the simulated world, seed 0, and
# passes when the ATE RMSE (SE(2)-aligned, m) is at most `max_ate_m`. `measured_ate_m` is
# what this checkout measured (docs/validation.md gives the command); the tolerances leave
# room for seed-to-seed spread, not for a broken implementation (dead reckoning scores
# 0.777 m here).
world: office-loop
world_seed: 1
seed: 0
backends:
  odometry: {max_ate_m: 0.80, measured_ate_m: 0.777}
  duckett-ga: {max_ate_m: 0.25, measured_ate_m: 0.112}
  pso-ga: {max_ate_m: 0.40, measured_ate_m: 0.220}
  ekf: {max_ate_m: 0.30, measured_ate_m: 0.233}
  fastslam: {max_ate_m: 0.40, measured_ate_m: 0.197}
  rbpf: {max_ate_m: 0.20, measured_ate_m: 0.118}
  gtsam-pose-graph: {max_ate_m: 0.05, measured_ate_m: 0.009}
  kiss-icp: {max_ate_m: 0.60, measured_ate_m: 0.461}
# Dead reckoning of the shared logs (../shared/data/README.md, ATE RMSE after SE(2)
# alignment, m), checked with --full to this absolute tolerance.
dead_reckoning_tolerance_m: 0.01
dead_reckoning:
  intel: 24.02
  aces: 5.42
  freiburg-079: 14.12
  fhw: 26.16
  freiburg-101: 8.56
  edmonton: 2.48
# gtsam's own Levenberg-Marquardt optimum on its pose graphs (gtsam.load2D + LM), reproduced
# through the gtsam-pose-graph backend's optimizer path to this relative tolerance.
graph_tolerance: 1.0e-3
graphs:
  w100: {initial: 38.54, final: 0.5689}
  w10000: {initial: 2.76e7, final: 144.867}
