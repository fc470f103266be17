# The Duckett GA, faithful and with each improvement switched on alone, against dead reckoning
# on the shared logs (freiburg-079, the long one, is in duckett-freiburg079.yaml).
# Figures in docs/duckett-ga.md come from:  slamkit run data/experiments/duckett-variants.yaml
name: duckett-variants
output: results/duckett-variants
seeds: [0, 1, 2]
workers: 2
datasets: [intel, aces, fhw, freiburg-101, edmonton]
backends:
  - {name: odometry}
  - {name: duckett-ga, label: ga-faithful}
  - {name: duckett-ga, label: ga-elitism, params: {elitism: 1}}
  - {name: duckett-ga, label: ga-odometry-init, params: {init: odometry}}
  - {name: duckett-ga, label: ga-additive, params: {rotation_mode: additive}}
  - {name: duckett-ga, label: ga-occupied-cells, params: {compactness: occupied_cells}}
  - {name: duckett-ga, label: ga-refine, params: {local_refinement: true}}
  - name: duckett-ga
    label: ga-combined
    params: {rotation_mode: additive, compactness: occupied_cells, init: odometry, elitism: 1,
             local_refinement: true}
metrics:
  rpe: null
