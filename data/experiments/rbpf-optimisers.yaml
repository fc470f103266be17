# The RBPF's four particle optimisers (none, firefly, gradient descent, ant colony) at the
# 30 particles of the gmapping comparison, and firefly at the paper's default 20, beside dead
# reckoning, on five shared logs; freiburg-079 (4791 scans) is in rbpf-optimisers-fr079.yaml,
# which writes to the same output folder.
# Figures in docs/rbpf.md come from:
#   slamkit run data/experiments/rbpf-optimisers.yaml
#   slamkit run data/experiments/rbpf-optimisers-fr079.yaml
#   python scripts/rbpf_table.py results/rbpf-optimisers
name: rbpf-optimisers
output: results/rbpf-optimisers
seeds: [0, 1, 2]
workers: 2
datasets: [intel, aces, fhw, freiburg-101, edmonton]
backends:
  - {name: odometry}
  - {name: rbpf, label: rbpf-none, params: {particles: 30, optimiser: none}}
  - {name: rbpf, label: rbpf-firefly, params: {particles: 30, optimiser: firefly}}
  - {name: rbpf, label: rbpf-gradient-descent, params: {particles: 30, optimiser: gradient-descent}}
  - {name: rbpf, label: rbpf-ant-colony, params: {particles: 30, optimiser: ant-colony}}
  - {name: rbpf, label: rbpf-firefly-20, params: {particles: 20, optimiser: firefly}}
metrics:
  rpe: null
