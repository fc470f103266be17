# Landmark SLAM on the shared CARMEN logs, with point landmarks (corners, small isolated
# clusters) extracted from the laser scans (toolkit/landmarks/extract.py). The ids of the
# simulated worlds are not used here either: their scans go through the same extractor.
# Writes to the same folder as landmarks-ids.yaml; see there for the commands. freiburg-079
# (4791 scans) is in landmarks-scans-fr079.yaml.
name: landmarks
output: results/landmarks
seeds: [0, 1, 2]
workers: 2
datasets:
  - {name: office-loop}
  - {name: intel, when_available: true}
  - {name: aces, when_available: true}
  - {name: fhw, when_available: true}
  - {name: freiburg-101, when_available: true}
  - {name: edmonton, when_available: true}
backends:
  - {name: odometry}
  - {name: ekf, label: ekf-scans, params: {landmark_source: scans}}
  - {name: ekf, label: ekf-scans-sparse, params: {landmark_source: scans, update: sparse}}
  - {name: fastslam, label: fastslam1-scans, params: {landmark_source: scans}}
  - {name: fastslam, label: fastslam2-scans, params: {landmark_source: scans, version: 2}}
metrics:
  rpe: null
