# PSO+GA (Omranpour & Shiry) on every shared log: the local search alone (section 3.1) and the
# full method with the global search on loops (section 3.2), beside dead reckoning.
# Figures in docs/pso-ga.md come from:  slamkit run data/experiments/pso-ga.yaml
name: pso-ga
output: results/pso-ga
seeds: [0, 1, 2]
workers: 2
datasets: [intel, aces, fhw, freiburg-101, edmonton, freiburg-079]
backends:
  - {name: odometry}
  - {name: pso-ga, label: pso-local, params: {global_search: false}}
  - {name: pso-ga, label: pso-ga}
  - {name: pso-ga, label: pso-ga-elitism, params: {elitism: true}}
metrics:
  rpe: null
