"""``ekf``: EKF-SLAM with point landmarks on filterpy (importing this registers the backend)."""

from backends.ekf.backend import EkfBackend
from backends.ekf.config import EkfConfig
from backends.ekf import benchmark  # noqa: F401  (registers `bench ekf`)

__all__ = ["EkfBackend", "EkfConfig", "benchmark"]
