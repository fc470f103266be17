# The four RBPF optimisers at 30 particles on freiburg-079 (4791 scans, 360 beams), the log the
# five-log sweep (rbpf-optimisers.yaml) leaves out for its cost. Same output folder, so
#   python scripts/rbpf_table.py results/rbpf-optimisers
# prints all six logs. Firefly at the paper's 20 particles on this log is in the quickstart.
# Session 6 ran none and firefly only (docs/rbpf.md says why).
name: rbpf-optimisers
output: results/rbpf-optimisers
seeds: [0, 1, 2]
workers: 2
datasets: [freiburg-079]
backends:
  - {name: odometry}
  - {name: rbpf, label: rbpf-none, params: {particles: 30, optimiser: none}}
  - {name: rbpf, label: rbpf-firefly, params: {particles: 30, optimiser: firefly}}
  - {name: rbpf, label: rbpf-gradient-descent, params: {particles: 30, optimiser: gradient-descent}}
  - {name: rbpf, label: rbpf-ant-colony, params: {particles: 30, optimiser: ant-colony}}
metrics:
  rpe: null
