# The Duckett GA on freiburg-079 (4791 scans, the paper's own building): faithful, the
# variant with the best average rank on the other logs (elitism), and additive rotation.
# Figures in docs/duckett-ga.md come from:  slamkit run data/experiments/duckett-freiburg079.yaml
name: duckett-freiburg079
output: results/duckett-freiburg079
seeds: [0, 1, 2]
workers: 1
datasets: [freiburg-079]
backends:
  - {name: odometry}
  - {name: duckett-ga, label: ga-faithful}
  - {name: duckett-ga, label: ga-elitism, params: {elitism: 1}}
  - {name: duckett-ga, label: ga-additive, params: {rotation_mode: additive}}
metrics:
  rpe: null
