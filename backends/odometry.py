"""Dead reckoning: the odometry increments chained from the start pose.

The floor every SLAM backend must beat; no randomness, no map.
"""

from __future__ import annotations

import numpy as np
from pydantic import Field

from toolkit import se2
from toolkit.backend import BackendConfig, OnlineBackend
from toolkit.registry import register_backend
from toolkit.types import Log


class OdometryConfig(BackendConfig):
    """Dead-reckoning settings."""

    start_at_initial_pose: bool = Field(
        True,
        description="Start at the log's initial pose (else at the origin); ATE is unaffected.",
    )


@register_backend("odometry", config=OdometryConfig, needs={"odometry"})
class OdometryBackend(OnlineBackend):
    """Chain ``x_k = x_{k-1} ⊕ u_{k-1}`` (SE(2) composition) over the log."""

    def start(self, log: Log, rng: np.random.Generator) -> np.ndarray:
        self._pose = log.initial_pose.copy() if self.config.start_at_initial_pose else np.zeros(3)
        return self._pose

    def step(self, k: int, log: Log) -> np.ndarray:
        self._pose = se2.compose(self._pose, log.odometry[k - 1])
        return self._pose
