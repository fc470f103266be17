"""``gtsam-pose-graph``: a scan-matching pose graph over key scans, optimised by gtsam
(Levenberg-Marquardt or iSAM2). Importing this package registers the backend.

gtsam is imported only when the backend runs (``pip install gtsam``).
"""

from backends.gtsam_pose_graph.backend import GtsamPoseGraphBackend
from backends.gtsam_pose_graph.config import GtsamPoseGraphConfig
from backends.gtsam_pose_graph.graph import GrowingGraph
from backends.gtsam_pose_graph import benchmark  # noqa: F401  (registers `bench gtsam`)

__all__ = ["GtsamPoseGraphBackend", "GtsamPoseGraphConfig", "GrowingGraph"]
