"""Point-landmark kernels shared by the landmark backends (EKF-SLAM, FastSLAM).

* :mod:`toolkit.landmarks.model` — the range-bearing measurement model, its inverse and
  Jacobians, and the odometry motion model's Jacobians and noise.
* :mod:`toolkit.landmarks.association` — nearest-neighbour (χ²-gated) and joint-compatibility
  (JCBB) data association.
* :mod:`toolkit.landmarks.extract` — point landmarks (corners, small isolated clusters) from
  laser scans, so landmark backends run on the CARMEN logs.
* :mod:`toolkit.landmarks.source` — the observations a backend runs on (the log's, or the
  scans' features) and the odometry covariance of every step.
* :mod:`toolkit.landmarks.config` and :mod:`toolkit.landmarks.inputs` — the config fields the
  landmark backends share, and what they read from a log before the first step.
* :mod:`toolkit.landmarks.smoother` — the batch gtsam solution used as the Victoria Park
  reference.
"""
