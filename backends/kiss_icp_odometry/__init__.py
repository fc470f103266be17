"""``kiss-icp``: KISS-ICP odometry on planar laser scans (importing this registers it).

Vizzo et al., "KISS-ICP: In Defense of Point-to-Point ICP -- Simple, Accurate, and Robust
Registration If Done the Right Way", IEEE RA-L 2023, through the ``kiss-icp`` package, which
is imported only when the backend runs (``pip install kiss-icp``).
"""

from backends.kiss_icp_odometry.backend import (
    KissICPBackend, lift_scans, matrix_to_pose, pose_to_matrix, register_frame)
from backends.kiss_icp_odometry.config import KissICPConfig
from backends.kiss_icp_odometry import benchmark  # noqa: F401  (registers `bench kiss-icp`)

__all__ = ["KissICPBackend", "KissICPConfig", "lift_scans", "matrix_to_pose", "pose_to_matrix",
           "register_frame"]
