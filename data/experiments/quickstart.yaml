# The quickstart: every registered backend on the simulated worlds and, when the data path
# holds them, on the shared real logs. `make run` runs it; results go to results/quickstart.
name: quickstart
output: results/quickstart
seeds: [0, 1, 2]
datasets:
  - office-loop
  - long-corridor
  - {name: intel, when_available: true}
  - {name: aces, when_available: true}
  - {name: freiburg-079, when_available: true}
  - {name: fhw, when_available: true}
  - {name: freiburg-101, when_available: true}
  - {name: edmonton, when_available: true}
backends: all
backend_defaults:
  # The same trajectory as filterpy's own update (docs/landmark-slam.md), at O(n²) instead of
  # O(n³): on freiburg-079 209 s a seed instead of 1296.
  ekf: {update: sparse}
metrics:
  ate: {align: se2}
  rpe: {delta: 1.0, unit: m}
