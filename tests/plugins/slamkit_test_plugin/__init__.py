"""An external backend package, as a third party would write one, for the registry tests.

It is found only through the ``slamkit.backends`` entry point declared in the neighbouring
``slamkit_test_plugin-0.1.dist-info`` when ``tests/plugins`` is on ``PYTHONPATH``.
"""

from __future__ import annotations

import os
import signal
import time

from pydantic import Field

from toolkit import se2
from toolkit.backend import Backend, BackendConfig, Estimate, OnlineBackend
from toolkit.registry import register_backend


class NoisyOdometryConfig(BackendConfig):
    """Dead reckoning plus rng noise, to test determinism per seed."""

    sigma: float = Field(0.01, ge=0, description="Noise added to each increment, metres.")


@register_backend("plugin-noisy-odometry", config=NoisyOdometryConfig, needs={"odometry"})
class NoisyOdometry(OnlineBackend):
    """Dead reckoning with Gaussian noise on every increment (uses the run's rng)."""

    def start(self, log, rng):
        self._rng, self._pose = rng, log.initial_pose.copy()
        return self._pose

    def step(self, k, log):
        noise = self._rng.normal(0.0, self.config.sigma, 3)
        self._pose = se2.compose(self._pose, log.odometry[k - 1] + noise)
        return self._pose


class MisbehaveConfig(BackendConfig):
    """How to misbehave."""

    mode: str = Field("raise", description="raise | kill | sleep")
    seconds: float = Field(0.0, ge=0, description="Sleep this long first.")
    pid_file: str = Field("", description="Write the worker's pid here before sleeping.")


@register_backend("plugin-misbehave", config=MisbehaveConfig, needs={"odometry"})
class Misbehave(Backend):
    """Raises, kills its own process, or sleeps, to test that the sweep survives."""

    def run(self, log, rng, progress=None):
        if self.config.pid_file:
            with open(self.config.pid_file, "w") as fh:
                fh.write(str(os.getpid()))
        time.sleep(self.config.seconds)
        if self.config.mode == "raise":
            raise RuntimeError("deliberate failure")
        if self.config.mode == "kill":
            os.kill(os.getpid(), signal.SIGKILL)
        return Estimate(log.dead_reckoning())


@register_backend("plugin-needs-landmarks", config=BackendConfig, needs={"odometry", "landmarks", "scans"})
class NeedsLandmarks(OnlineBackend):
    """Needs scans and landmarks, to test 'not applicable'."""

    def start(self, log, rng):
        return log.initial_pose

    def step(self, k, log):
        return log.initial_pose
