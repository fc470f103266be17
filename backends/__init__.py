"""Built-in SLAM backends. Importing this package registers them all.

The package is announced to :mod:`toolkit.registry` through the ``slamkit.backends`` entry
point in ``pyproject.toml``, the same way an external package adds its own backends.
"""

from backends import odometry  # noqa: F401  (registers "odometry")
from backends import duckett_ga  # noqa: F401
from backends import kiss_icp_odometry  # noqa: F401  (registers "kiss-icp")
from backends import pso_ga  # noqa: F401  (registers "pso-ga")
from backends import gtsam_pose_graph  # noqa: F401  (registers "gtsam-pose-graph")
from backends import rbpf  # noqa: F401  (registers "rbpf")
from backends import ekf  # noqa: F401  (registers "ekf")
from backends import fastslam  # noqa: F401  (registers "fastslam")
