# The four RBPF optimisers at 30 particles on freiburg-079 (4791 scans, 360 beams), the log the
# five-log sweep (rbpf-optimisers.yaml) leaves out for its cost. Same output folder, so
#   python scripts/rbpf_table.py results/rbpf-optimisers
# prints all six logs. Firefly at the paper's 20 particles on this log is in the quickstart.
# Its wheel odometry is grossly wrong in places (docs/rbpf.md). With the motion model in the
# weights (motion_in_weight: true, the default before session 8) plain gmapping lost the log at
# two seeds of three and the optimisers needed the gated correlative seed (seed_search: gated,
# not in the paper); with the default weights they run as on the other logs, and plain
# gmapping with the gate runs beside them for comparison.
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
  - {name: rbpf, label: rbpf-none-gated, params: {particles: 30, optimiser: none, seed_search: gated}}
metrics:
  rpe: null
