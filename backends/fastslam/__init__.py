"""``fastslam``: FastSLAM 1.0 / 2.0 with point landmarks (importing this registers the backend)."""

from backends.fastslam.backend import FastSlamBackend
from backends.fastslam.config import FastSlamConfig

__all__ = ["FastSlamBackend", "FastSlamConfig"]
