# The four RBPF optimisers at 30 particles on freiburg-079 (4791 scans, 360 beams), the log the
# five-log sweep (rbpf-optimisers.yaml) leaves out for its cost. Same output folder, so
#   python scripts/rbpf_table.py results/rbpf-optimisers
# prints all six logs. Firefly at the paper's 20 particles on this log is in the quickstart.
# Plain gmapping (rbpf-none, the defaults) loses this log at some seeds, because its wheel
# odometry is grossly wrong in places (docs/rbpf.md); the four optimisers therefore run with
# the gated correlative seed (seed_search: gated, not in the paper) beside it.
name: rbpf-optimisers
output: results/rbpf-optimisers
seeds: [0, 1, 2]
workers: 2
datasets: [freiburg-079]
backends:
  - {name: odometry}
  - {name: rbpf, label: rbpf-none, params: {particles: 30, optimiser: none}}
  - {name: rbpf, label: rbpf-none-gated, params: {particles: 30, optimiser: none, seed_search: gated}}
  - {name: rbpf, label: rbpf-firefly-gated, params: {particles: 30, optimiser: firefly, seed_search: gated}}
  - {name: rbpf, label: rbpf-gradient-descent-gated, params: {particles: 30, optimiser: gradient-descent, seed_search: gated}}
  - {name: rbpf, label: rbpf-ant-colony-gated, params: {particles: 30, optimiser: ant-colony, seed_search: gated}}
metrics:
  rpe: null
