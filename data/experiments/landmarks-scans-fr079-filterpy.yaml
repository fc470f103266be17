# The EKF with filterpy's update on freiburg-079, one seed (see landmarks-scans-fr079.yaml).
name: landmarks
output: results/landmarks
seeds: [0]
workers: 1
datasets:
  - {name: freiburg-079, when_available: true}
backends:
  - {name: ekf, label: ekf-scans, params: {landmark_source: scans}}
metrics:
  rpe: null
