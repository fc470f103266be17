# The four RBPF optimisers at 30 particles on edmonton with a 50 m usable range instead of the
# default 20 m. Edmonton has the most beams beyond 20 m of the six logs (6.8 % of its returns,
# against 0.2-4 % elsewhere), and plain gmapping there went from 0.33 to 0.13 m ATE with the
# longer range (docs/rbpf.md). 50 m is about the log's own sensor range (51.1 m).
# Figures in docs/rbpf.md come from:
#   slamkit run data/experiments/rbpf-edmonton-range.yaml
#   python scripts/rbpf_table.py results/rbpf-edmonton-range
name: rbpf-edmonton-range
output: results/rbpf-edmonton-range
seeds: [0, 1, 2]
workers: 1
datasets: [edmonton]
backends:
  - {name: rbpf, label: rbpf-none-50m, params: {particles: 30, optimiser: none, max_range: 50}}
  - {name: rbpf, label: rbpf-firefly-50m, params: {particles: 30, optimiser: firefly, max_range: 50}}
  - {name: rbpf, label: rbpf-gradient-descent-50m, params: {particles: 30, optimiser: gradient-descent, max_range: 50}}
  - {name: rbpf, label: rbpf-ant-colony-50m, params: {particles: 30, optimiser: ant-colony, max_range: 50}}
metrics:
  rpe: null
