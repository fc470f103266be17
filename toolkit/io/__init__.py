"""Readers and writers of log, trajectory and pose-graph files.

* :func:`read_carmen` — CARMEN laser logs (raw or "corrected"), plain or gzip.
* :func:`read_tum`, :func:`write_tum` — TUM trajectories (``stamp x y z qx qy qz qw``).
* :func:`read_pose_graph`, :func:`write_g2o` — 2D pose graphs (g2o and TORO).
* :func:`read_victoria_park` — gtsam's ``victoria_park.txt`` landmark log.

Every reader raises :class:`~toolkit.errors.LogFormatError` naming the file and line.
"""

from toolkit.io.carmen import read_carmen
from toolkit.io.g2o import read_pose_graph, write_g2o
from toolkit.io.tum import read_tum, write_tum
from toolkit.io.victoria import read_victoria_park

__all__ = [
    "read_carmen",
    "read_pose_graph",
    "read_tum",
    "read_victoria_park",
    "write_g2o",
    "write_tum",
]
