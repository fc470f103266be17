# Landmark SLAM on freiburg-079 (4791 scans, 360 beams; about 900 landmarks by the end) through
# the feature extractor. filterpy's Joseph-form update costs O(n³) in the state size here, so
# the EKF with it (ekf-scans) runs once, in landmarks-scans-fr079-filterpy.yaml: the EKF draws
# no random numbers, and its three seeds of every other log are identical to the last digit.
# Same output folder as landmarks-ids.yaml; see there for the commands.
name: landmarks
output: results/landmarks
seeds: [0, 1, 2]
workers: 2
datasets:
  - {name: freiburg-079, when_available: true}
backends:
  - {name: odometry}
  - {name: ekf, label: ekf-scans-sparse, params: {landmark_source: scans, update: sparse}}
  - {name: fastslam, label: fastslam1-scans, params: {landmark_source: scans}}
  - {name: fastslam, label: fastslam2-scans, params: {landmark_source: scans, version: 2}}
metrics:
  rpe: null
