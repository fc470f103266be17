"""``slamkit bench ekf``: cost of one EKF-SLAM step against the number of landmarks.

EKF-SLAM's update touches the whole covariance, so its cost grows at least with the square
of the number of landmarks L (Probabilistic Robotics, section 10.2.4); filterpy's Joseph-form
update multiplies full ``n x n`` matrices and grows with L³. For each L the benchmark builds a
state with L landmarks and times predict + one update with ``observations`` paired landmarks,
for both update methods, and one augmentation for both storages.

``slamkit bench ekf --format json`` prints ``update_ms_filterpy``, ``update_ms_sparse`` (lists
over ``landmarks``), their log-log slopes, and ``augment_ms_rebuild`` / ``augment_ms_preallocate``.
"""

from __future__ import annotations

import time
from typing import Any

import numpy as np

from backends.ekf.state import LandmarkEkf
from toolkit.landmarks import model
from toolkit.registry import register_benchmark

_R = np.diag([0.05**2, np.radians(1.0) ** 2])


def _state(n_landmarks: int, storage: str, capacity: int, rng: np.random.Generator) -> LandmarkEkf:
    """A filter with ``n_landmarks`` landmarks within 10 m, correlated through the robot."""
    ekf = LandmarkEkf(np.zeros(3), storage=storage, capacity=capacity)
    ekf.predict(np.array([0.5, 0.0, 0.05]), np.diag([1e-3, 1e-3, 1e-4]))
    z = np.column_stack([rng.uniform(1, 10, n_landmarks), rng.uniform(-np.pi, np.pi, n_landmarks)])
    ekf.augment(z, np.broadcast_to(_R, (n_landmarks, 2, 2)))
    return ekf


def _time_update(ekf: LandmarkEkf, method: str, observations: int, repeats: int) -> float:
    """Median wall ms of predict + one update with ``observations`` paired landmarks."""
    times = []
    idx = np.arange(observations)
    for _ in range(repeats):
        z = model.observe(ekf.pose, ekf.landmarks()[idx]) + 0.01
        start = time.perf_counter()
        ekf.predict(np.array([0.1, 0.0, 0.01]), np.diag([1e-4, 1e-4, 1e-5]))
        ekf.update(idx, z, np.broadcast_to(_R, (observations, 2, 2)), method)
        times.append(time.perf_counter() - start)
    return 1e3 * float(np.median(times))


def _slope(x: list[int], y: list[float]) -> float:
    """Least-squares slope of log y against log x (the exponent of the growth)."""
    return float(np.polyfit(np.log(x), np.log(y), 1)[0])


@register_benchmark("ekf", "EKF-SLAM step cost against the number of landmarks: filterpy's "
                    "update against the sparse one, rebuilt against preallocated state "
                    "(params: landmarks, observations, repeats)")
def bench_ekf(landmarks: str = "50,100,200,400,800", observations: int = 3,
              repeats: int = 5, seed: int = 0) -> dict[str, Any]:
    """Time one EKF step for each landmark count.

    Parameters
    ----------
    landmarks : str
        Comma-separated landmark counts L.
    observations : int
        Paired observations per update.
    repeats : int
        Timed steps per figure (the median is reported).
    seed : int

    Returns
    -------
    dict
        ``landmarks`` (list of L), ``update_ms_filterpy`` and ``update_ms_sparse`` (median ms
        per predict + update), ``slope_filterpy`` and ``slope_sparse`` (log-log exponents),
        ``augment_ms_rebuild`` and ``augment_ms_preallocate`` (ms to add one landmark to a
        state of L, the latter with room for 2 max(L) landmarks), ``observations``.
    """
    counts = [int(c) for c in str(landmarks).split(",")]
    rng = np.random.default_rng(seed)
    out: dict[str, Any] = {"landmarks": counts, "observations": observations}
    for method in ("filterpy", "sparse"):
        out[f"update_ms_{method}"] = [
            round(_time_update(_state(n, "rebuild", 1, rng), method, observations, repeats), 3)
            for n in counts]
        out[f"slope_{method}"] = round(_slope(counts, out[f"update_ms_{method}"]), 2)
    for storage in ("rebuild", "preallocate"):
        ms = []
        for n in counts:
            ekf = _state(n, storage, 2 * max(counts), rng)
            start = time.perf_counter()
            ekf.augment(np.array([[5.0, 0.3]]), _R[None])
            ms.append(round(1e3 * (time.perf_counter() - start), 3))
        out[f"augment_ms_{storage}"] = ms
    return out
