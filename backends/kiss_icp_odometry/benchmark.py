"""Overhead of the ``kiss-icp`` backend over calling kiss-icp directly, on intel.

Both sides register the same scans with the same config and guess mode. The direct side
(:func:`direct_poses`) gets the lifted points and the odometry matrices ready-made and calls
the public ``KissICP.register_frame``; for the odometry guess it sets ``last_delta`` to the
odometry increment first, so that ``register_frame``'s prediction ``last_pose @ last_delta``
is the odometry guess. The backend side is a whole :meth:`KissICPBackend.run`: lifting, the
per-step bookkeeping and the diagnostics included.
"""

from __future__ import annotations

import logging
import statistics
import time
from typing import Any

import numpy as np

from backends.kiss_icp_odometry.backend import (
    KissICPBackend, lift_scans, make_kiss_icp, matrix_to_pose, pose_to_matrix)
from backends.kiss_icp_odometry.config import KissICPConfig
from toolkit import se2
from toolkit.datasets import shared_carmen_log
from toolkit.registry import register_benchmark
from toolkit.types import Log

logger = logging.getLogger(__name__)

LOG_FILE = "intel-corrected.log.gz"
REPEATS = 7


def load_benchmark_log() -> Log:
    """intel from the data path, or :class:`DatasetNotFoundError`."""
    return shared_carmen_log(LOG_FILE, "the kiss-icp benchmark")

def direct_poses(frames: list[np.ndarray], odometry: np.ndarray | None,
                 config: KissICPConfig) -> np.ndarray:
    """kiss-icp's own loop: ``KissICP.register_frame`` on every frame.

    Parameters
    ----------
    frames : list of ndarray, each (M_k, 3)
        Points per scan, metres (:func:`lift_scans`).
    odometry : ndarray, shape (N - 1, 4, 4), or None
        Odometry increments as matrices, to be the prediction; None for kiss-icp's
        constant-velocity prediction.
    config : KissICPConfig

    Returns
    -------
    ndarray, shape (N, 4, 4)
        kiss-icp's pose of every scan (identity at scan 0).
    """
    kiss = make_kiss_icp(config)
    poses = np.empty((len(frames), 4, 4))
    for k, frame in enumerate(frames):
        if odometry is not None and k > 0:
            kiss.last_delta = odometry[k - 1]
        kiss.register_frame(frame, np.zeros(0))
        poses[k] = kiss.last_pose
    return poses


def paired_overhead(backend_s: list[float], direct_s: list[float]) -> float:
    """Median over back-to-back pairs of ``backend / direct``, minus 1.

    Parameters
    ----------
    backend_s, direct_s : list of float, length R
        Seconds of repeat r on each side, run one right after the other.

    Returns
    -------
    float
        The relative overhead of the backend, e.g. 0.05 for 5 %.
    """
    ratios = [b / d for b, d in zip(backend_s, direct_s, strict=True)]
    return statistics.median(ratios) - 1.0


@register_benchmark("kiss-icp", "the kiss-icp backend on 500 intel scans; overhead over calling "
                    "kiss-icp directly on the same points")
def bench_kiss_icp_overhead(n_scans: int = 500, config: KissICPConfig | None = None,
                            repeats: int = REPEATS) -> dict[str, Any]:
    """Time the backend against kiss-icp called directly, on the first scans of intel.

    Parameters
    ----------
    n_scans : int
        Scans of intel to register (it has 910).
    config : KissICPConfig, optional
        Default: the backend's defaults (odometry guess).
    repeats : int
        Interleaved repeats (backend, direct, backend, ...). Each time is their median; the
        overheads are the median of the ratio within each back-to-back pair, so that a
        machine whose speed drifts between pairs does not show as overhead.

    Returns
    -------
    dict
        ``backend_s``, ``direct_s`` (wall seconds), ``overhead`` (:func:`paired_overhead`
        of the wall times), the same in process CPU time (``backend_cpu_s``,
        ``direct_cpu_s``, ``cpu_overhead``), ``scans``, ``initial_guess``, and
        ``max_pose_difference`` (largest difference of x, y or theta between the two
        trajectories, rounding only).
    """
    config = config if config is not None else KissICPConfig()
    log = load_benchmark_log().head(n_scans)
    frames = lift_scans(log.scans)
    odometry = pose_to_matrix(log.odometry) if config.initial_guess == "odometry" else None
    backend = KissICPBackend(config)
    make_kiss_icp(config)  # import kiss-icp before timing either side
    wall: dict[str, list[float]] = {"backend": [], "direct": []}
    cpu: dict[str, list[float]] = {"backend": [], "direct": []}
    for _ in range(repeats):
        for side in ("backend", "direct"):
            started, started_cpu = time.perf_counter(), time.process_time()
            if side == "backend":
                estimate = backend.run(log, np.random.default_rng(0))
            else:
                poses = direct_poses(frames, odometry, config)
            wall[side].append(time.perf_counter() - started)
            cpu[side].append(time.process_time() - started_cpu)
    direct = se2.compose(log.initial_pose, matrix_to_pose(poses))
    diff = estimate.trajectory.poses - direct
    diff[:, 2] = se2.wrap_angle(diff[:, 2])
    result = {"backend_s": statistics.median(wall["backend"]),
              "direct_s": statistics.median(wall["direct"]),
              "backend_cpu_s": statistics.median(cpu["backend"]),
              "direct_cpu_s": statistics.median(cpu["direct"]),
              "scans": len(log), "initial_guess": config.initial_guess,
              "max_pose_difference": float(np.abs(diff).max())}
    result["overhead"] = paired_overhead(wall["backend"], wall["direct"])
    result["cpu_overhead"] = paired_overhead(cpu["backend"], cpu["direct"])
    logger.info("kiss-icp on %d intel scans: backend %.3f s, direct %.3f s (%+.1f %% over pairs)",
                len(log), result["backend_s"], result["direct_s"], 100 * result["overhead"])
    return result

