"""KISS-ICP as a 2D odometry front end: the ``kiss-icp`` backend.

Vizzo et al., "KISS-ICP: In Defense of Point-to-Point ICP -- Simple, Accurate, and Robust
Registration If Done the Right Way", IEEE RA-L 8(2), 2023. Every scan is lifted to 3D points
at z = 0 (hits only) and registered by kiss-icp's point-to-point ICP against its local voxel
map (Sec. III), starting from a prediction: kiss-icp's constant-velocity model (Sec. III-B),
or the log's wheel-odometry increment. kiss-icp's 6-DoF poses are projected onto
``(x, y, yaw)``; with all points at z = 0 the normal equations have no out-of-plane terms,
so z, roll and pitch stay zero.

``KissICP.register_frame`` takes no prediction: it always starts ICP from
``last_pose @ last_delta``, and returns neither the threshold nor the prediction. (Overwriting
``last_delta`` with the odometry increment before the call makes that the odometry guess; the
benchmark's direct path does so.) :func:`register_frame` repeats that method's few lines
(kiss-icp 1.3, ``kiss_icp/kiss_icp.py``) on the components of a ``KissICP`` object, with the
prediction as an argument and the threshold and correction as results. With kiss-icp's own
prediction it gives ``KissICP.register_frame``'s poses, map and threshold bit for bit, and
the backend's trajectories equal kiss-icp's own loop in both modes (tested).

On the six shared CARMEN logs (ATE RMSE after SE(2) alignment, one run each; dead reckoning
in brackets) the constant-velocity prediction loses track: 12-20 m with the defaults, 14-26 m
with kiss-icp's shipped 100 m / 1 m settings. Scans there are far apart for it (median
0.7 m and 22 deg on intel, 1 m and 11 deg on aces, up to 30 deg at the 90th percentile), and
it fails on freiburg-079 too (median 0.1 m and 2 deg, 8 deg at the 90th percentile). With the
odometry guess and the defaults: intel 7.2 (24.0), aces 0.78 (5.42), freiburg-079 4.1
(14.1), fhw 2.4 (26.2), freiburg-101 0.12 (8.56), edmonton 0.38 (2.48) m. Hence
``initial_guess="odometry"`` by default. These figures move a lot with the voxel size and
range (aces: 0.8 to 9.5 m between 0.25 and 0.35 m voxels): a front end without loop closure
is at the mercy of a few failed registrations.
"""

from __future__ import annotations

import logging
import math
import time
from typing import Any

import numpy as np

from backends.kiss_icp_odometry.config import KissICPConfig
from toolkit import se2
from toolkit.backend import Estimate, OnlineBackend
from toolkit.errors import NotApplicableError
from toolkit.optional import require
from toolkit.registry import register_backend
from toolkit.types import Log, Scans, Trajectory

logger = logging.getLogger(__name__)

#: kiss-icp ignores per-point time stamps when deskew is off.
_NO_STAMPS = np.zeros(0)


def pose_to_matrix(pose: np.ndarray) -> np.ndarray:
    """Lift SE(2) poses to SE(3) matrices: rotation about z, translation in the plane.

    Parameters
    ----------
    pose : ndarray, shape (3,) or (N, 3)
        ``(x, y, theta)``, metres and radians.

    Returns
    -------
    ndarray, shape (4, 4) or (N, 4, 4)
    """
    p = np.asarray(pose, dtype=float)
    c, s = np.cos(p[..., 2]), np.sin(p[..., 2])
    m = np.zeros(p.shape[:-1] + (4, 4))
    m[..., 0, 0], m[..., 0, 1], m[..., 0, 3] = c, -s, p[..., 0]
    m[..., 1, 0], m[..., 1, 1], m[..., 1, 3] = s, c, p[..., 1]
    m[..., 2, 2] = m[..., 3, 3] = 1.0
    return m


def matrix_to_pose(matrix: np.ndarray) -> np.ndarray:
    """Project SE(3) matrices onto SE(2): ``(t_x, t_y, atan2(R_10, R_00))``.

    Parameters
    ----------
    matrix : ndarray, shape (4, 4) or (N, 4, 4)

    Returns
    -------
    ndarray, shape (3,) or (N, 3)
        Metres and radians, theta in ``[-pi, pi)``.
    """
    m = np.asarray(matrix, dtype=float)
    theta = se2.wrap_angle(np.arctan2(m[..., 1, 0], m[..., 0, 0]))
    return np.stack([m[..., 0, 3], m[..., 1, 3], theta], axis=-1)


def lift_scans(scans: Scans) -> list[np.ndarray]:
    """Every scan's hits as 3D points at z = 0 in the robot frame.

    No-return beams (``range >= scans.max_range``) are dropped here; kiss-icp's preprocessor
    then drops points outside ``(min_range, max_range)`` of the config.

    Parameters
    ----------
    scans : Scans
        N scans of B beams.

    Returns
    -------
    list of ndarray, each of shape (M_k, 3)
        Metres, C-contiguous float64 (what kiss-icp's bindings take without a copy).
    """
    hit = scans.ranges < scans.max_range
    r = scans.ranges[hit]
    a = np.broadcast_to(scans.angles, scans.ranges.shape)[hit]
    points = np.zeros((len(r), 3))
    points[:, 0] = r * np.cos(a)
    points[:, 1] = r * np.sin(a)
    # Row blocks of a C-contiguous array: contiguous views, one per scan.
    return np.split(points, np.cumsum(hit.sum(axis=1))[:-1])


def kiss_config(config: KissICPConfig) -> Any:
    """The ``kiss_icp.config.KISSConfig`` of a :class:`KissICPConfig`, deskew off.

    Every section is given explicitly, so ``KISS_ICP_*`` environment variables (``KISSConfig``
    is a pydantic-settings model) cannot change it.
    """
    require("kiss_icp")
    from kiss_icp.config import KISSConfig
    from kiss_icp.config.config import (
        AdaptiveThresholdConfig, DataConfig, MappingConfig, RegistrationConfig)

    return KISSConfig(
        data=DataConfig(max_range=config.max_range, min_range=config.min_range, deskew=False),
        mapping=MappingConfig(voxel_size=config.resolved_voxel_size,
                              max_points_per_voxel=config.max_points_per_voxel),
        registration=RegistrationConfig(max_num_iterations=config.max_num_iterations,
                                        convergence_criterion=config.convergence_criterion,
                                        max_num_threads=config.max_num_threads),
        adaptive_threshold=AdaptiveThresholdConfig(fixed_threshold=config.fixed_threshold,
                                                   initial_threshold=config.initial_threshold,
                                                   min_motion_th=config.min_motion_th),
    )


def make_kiss_icp(config: KissICPConfig) -> Any:
    """A fresh ``kiss_icp.kiss_icp.KissICP`` (pose at the identity, empty map)."""
    require("kiss_icp")
    from kiss_icp.kiss_icp import KissICP

    return KissICP(config=kiss_config(config))


def register_frame(odometry: Any, frame: np.ndarray,
                   initial_guess: np.ndarray) -> tuple[np.ndarray, float, int, int]:
    """``KissICP.register_frame`` (kiss-icp 1.3) with the ICP prediction as an argument.

    The same steps on the same components, in the same order: preprocess (range filter;
    deskew is off), voxelize, adaptive threshold sigma, ICP of the source points against
    the local map within ``3 sigma`` with kernel scale sigma (Vizzo et al., Eqs. 9-12),
    threshold update from the model deviation ``inverse(guess) @ pose`` (Sec. III-C), map
    update, then ``last_delta`` and ``last_pose``.

    Parameters
    ----------
    odometry : kiss_icp.kiss_icp.KissICP
        Updated in place.
    frame : ndarray, shape (M, 3)
        Points in the sensor frame, metres.
    initial_guess : ndarray, shape (4, 4)
        Predicted pose of this frame in kiss-icp's world frame.

    Returns
    -------
    model_deviation : ndarray, shape (4, 4)
        ``inverse(initial_guess) @ new_pose``: what ICP changed.
    sigma : float
        The threshold used, metres.
    n_frame, n_source : int
        Points after preprocessing (mapped), and after downsampling (registered).
    """
    frame = odometry.preprocessor.preprocess(frame, _NO_STAMPS, odometry.last_delta)
    source, frame_downsample = odometry.voxelize(frame)
    sigma = odometry.adaptive_threshold.get_threshold()
    new_pose = odometry.registration.align_points_to_map(
        points=source, voxel_map=odometry.local_map, initial_guess=initial_guess,
        max_correspondance_distance=3 * sigma, kernel=sigma)
    model_deviation = np.linalg.inv(initial_guess) @ new_pose
    odometry.adaptive_threshold.update_model_deviation(model_deviation)
    odometry.local_map.update(frame_downsample, new_pose)
    odometry.last_delta = np.linalg.inv(odometry.last_pose) @ new_pose
    odometry.last_pose = new_pose
    return model_deviation, float(sigma), len(frame), len(source)


@register_backend("kiss-icp", config=KissICPConfig, needs={"odometry", "scans"})
class KissICPBackend(OnlineBackend):
    """KISS-ICP odometry (Vizzo et al., RA-L 2023) on the log's scans.

    The trajectory starts at ``log.initial_pose``: kiss-icp's poses ``T_k`` (identity at
    step 0) are left-composed with it, ``x_k = initial_pose ⊕ proj(T_k)``. Deterministic: no
    randomness is used (``rng`` is ignored), and with ``max_num_threads=1`` the same config
    gives bit-identical poses.

    Diagnostics (per step, step 0 included): ``points`` (registered source points),
    ``frame_points`` (points after the range filter), ``threshold`` (sigma, m),
    ``correction_m`` and ``correction_rad`` (what ICP moved the prediction: translation
    norm and heading of ``inverse(guess) @ pose``); and ``seconds`` (wall time from
    :meth:`start` to :meth:`finish`, lifting included), ``voxel_size`` (in force, m),
    ``initial_guess`` and ``config``.
    """

    config: KissICPConfig

    def start(self, log: Log, rng: np.random.Generator) -> np.ndarray:
        if log.scans is None:
            raise NotApplicableError("kiss-icp needs laser scans")
        self._started = time.perf_counter()
        self._kiss = make_kiss_icp(self.config)
        self._frames = lift_scans(log.scans)
        self._odometry = (pose_to_matrix(log.odometry)
                          if self.config.initial_guess == "odometry" else None)
        self._origin = pose_to_matrix(log.initial_pose)
        self._diag: dict[str, list] = {
            key: [] for key in ("points", "frame_points", "threshold", "correction_m",
                                "correction_rad")}
        return self._register(0, np.eye(4))

    def step(self, k: int, log: Log) -> np.ndarray:
        kiss = self._kiss
        delta = kiss.last_delta if self._odometry is None else self._odometry[k - 1]
        return self._register(k, kiss.last_pose @ delta)

    def _register(self, k: int, guess: np.ndarray) -> np.ndarray:
        deviation, sigma, n_frame, n_source = register_frame(self._kiss, self._frames[k], guess)
        d = self._diag
        d["points"].append(n_source)
        d["frame_points"].append(n_frame)
        d["threshold"].append(sigma)
        d["correction_m"].append(math.hypot(deviation[0, 3], deviation[1, 3]))
        d["correction_rad"].append(math.atan2(deviation[1, 0], deviation[0, 0]))
        # initial_pose ⊕ proj(T_k), composed as matrices: proj(lift(x0) @ T_k).
        pose = self._origin @ self._kiss.last_pose
        return np.array([pose[0, 3], pose[1, 3], math.atan2(pose[1, 0], pose[0, 0])])

    def finish(self, log: Log, trajectory: Trajectory) -> Estimate:
        seconds = time.perf_counter() - self._started
        diagnostics: dict[str, Any] = dict(self._diag)
        diagnostics.update(seconds=seconds, voxel_size=self.config.resolved_voxel_size,
                           initial_guess=self.config.initial_guess,
                           config=self.config.model_dump())
        logger.info("kiss-icp (%s guess): %d scans in %.2f s", self.config.initial_guess,
                    len(log), seconds)
        self._kiss = self._frames = self._odometry = None
        return Estimate(trajectory=trajectory, diagnostics=diagnostics)
