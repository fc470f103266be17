# The Duckett GA on freiburg-079 (4791 scans, the paper's own building): faithful vs combined.
# Figures in docs/duckett-ga.md come from:  slamkit run data/experiments/duckett-freiburg079.yaml
name: duckett-freiburg079
output: results/duckett-freiburg079
seeds: [0, 1, 2]
workers: 1
datasets: [freiburg-079]
backends:
  - {name: odometry}
  - {name: duckett-ga, label: ga-faithful}
  - name: duckett-ga
    label: ga-combined
    params: {rotation_mode: additive, compactness: occupied_cells, init: odometry, elitism: 1,
             local_refinement: true}
metrics:
  rpe: null
