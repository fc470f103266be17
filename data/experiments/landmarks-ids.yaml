# Landmark SLAM on the logs that carry landmark observations with ids: the two simulated worlds
# (exact ground truth) and Victoria Park (reference: the gtsam batch solution of the same
# measurements, toolkit/landmarks/smoother.py). Each filter with known ids and with data
# association. The CARMEN logs, through the feature extractor, are in landmarks-scans*.yaml
# (same output folder). Run with OPENBLAS_NUM_THREADS=1 (two workers share two cores). Figures in docs/landmark-slam.md come from:
#   slamkit run data/experiments/landmarks-ids.yaml
#   slamkit run data/experiments/landmarks-scans.yaml
#   slamkit run data/experiments/landmarks-scans-fr079.yaml
#   slamkit run data/experiments/landmarks-scans-fr079-filterpy.yaml
#   slamkit table results/landmarks
#   python scripts/landmark_figures.py results/landmarks
name: landmarks
output: results/landmarks
seeds: [0, 1, 2]
workers: 2
datasets: [office-loop, long-corridor, victoria-park]
backends:
  - {name: odometry}
  - {name: ekf, label: ekf-known, params: {association: known}}
  - {name: ekf, label: ekf-nearest, params: {association: nearest}}
  - {name: ekf, label: ekf-jcbb, params: {association: jcbb}}
  - {name: fastslam, label: fastslam1-known, params: {association: known}}
  - {name: fastslam, label: fastslam1-nearest, params: {association: nearest}}
  - {name: fastslam, label: fastslam2-known, params: {version: 2, association: known}}
  - {name: fastslam, label: fastslam2-nearest, params: {version: 2, association: nearest}}
  # Victoria Park's own odometry covariance is too tight to sample from: x16 variance.
  - {name: fastslam, label: fastslam1-known-odo16,
     params: {association: known, odometry_noise_scale: 16}}
  - {name: fastslam, label: fastslam2-known-odo16,
     params: {version: 2, association: known, odometry_noise_scale: 16}}
metrics:
  rpe: null
