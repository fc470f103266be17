"""Batch smoothing of a landmark log with gtsam: the full SLAM solution, all poses and landmarks.

The log's odometry and range-bearing sightings become one nonlinear least-squares problem
(smoothing and mapping, Dellaert & Kaess, "Square Root SAM: Simultaneous localization and
mapping via square root information smoothing", IJRR 25(12), 2006, eq. 4; Dellaert & Kaess,
"Factor graphs for robot perception", Found. Trends Robotics 6(1-2), 2017, Sec. 1.3 and 2):

    X*, L* = argmin  ||x_0 ⊖ x̄_0||²_P  +  Σ_k ||(x_k⁻¹ x_{k+1}) ⊖ u_k||²_{Σ_k}
                       +  Σ_m ||h(x_{s_m}, l_{j_m}) - z_m||²_{R_m}

with ``h`` the bearing and range of landmark ``l`` seen from pose ``x``. It is solved by
Levenberg–Marquardt, in the order of gtsam's ``python/gtsam/examples/PlanarSLAMExample.py``:
prior → between factors → landmark factors → initial values → optimizer parameters →
optimize. :func:`smooth_landmark_log` is the Victoria Park reference of ``data/datasets.yaml``.

The initial values matter on Victoria Park (``scripts/landmark_checks.py``): LM started from
dead reckoning stops in a local minimum (graph error 2.55e5), while LM started from an
incremental iSAM2 pass over the same factors (Kaess et al., "iSAM2", IJRR 31(2), 2012)
reaches 3173.49 — the value LM also reached from the EKF-SLAM solution in a one-off run.
iSAM2 takes one Gauss-Newton step per update, so the batches must be short: 10 steps per
update reach 3266 before LM, while 50 steps (one-off runs) did well on Victoria Park but left
the simulated office loop at 2.1e6. ``initialisation`` picks.
"""

from __future__ import annotations

import time
from dataclasses import dataclass
from typing import Any

import numpy as np

from toolkit import se2
from toolkit.landmarks.source import stored_odometry_covariance
from toolkit.optional import require
from toolkit.types import Log, Trajectory

#: Sigmas (x m, y m, theta rad) of the prior that pins pose 0 at ``log.initial_pose``; tight,
#: so the solution stays in the log's frame (it fixes the gauge, Dellaert & Kaess 2006 Sec. 3).
PRIOR_SIGMAS = (1e-6, 1e-6, 1e-6)

#: Swaps a (range, bearing) covariance into gtsam's BearingRange order (bearing, range).
_RANGE_BEARING_TO_BEARING_RANGE = np.array([[0.0, 1.0], [1.0, 0.0]])


@dataclass
class SmoothedSolution:
    """What :func:`smooth_landmark_log` returns.

    Attributes
    ----------
    trajectory : Trajectory
        Optimised pose at every log step, ``(N, 3)`` in m and rad; stamps are ``log.stamps``.
    landmark_ids : ndarray of int, shape (L,)
        Ids of the landmarks seen in the log, ascending.
    landmark_xy : ndarray, shape (L, 2)
        Their optimised positions in the world frame, metres, in ``landmark_ids`` order.
    initial_error, final_error : float
        gtsam's graph error ``Σ ½‖r‖²_Σ`` (dimensionless) at the initial values and the solution.
    iterations : int
        Levenberg–Marquardt iterations.
    seconds : float
        Wall time of the initial values (the iSAM2 pass, if any) and the LM optimisation,
        seconds (not building the graph).
    """

    trajectory: Trajectory
    landmark_ids: np.ndarray
    landmark_xy: np.ndarray
    initial_error: float
    final_error: float
    iterations: int
    seconds: float


def smooth_landmark_log(
    log: Log, *, odometry_sigmas: tuple[float, float, float] = (0.05, 0.05, 0.02),
    max_iterations: int = 100, initialisation: str = "incremental", batch_steps: int = 10,
) -> SmoothedSolution:
    """Jointly optimise the poses and landmarks of a landmark log (batch LM, Square Root SAM).

    Parameters
    ----------
    log : Log
        ``N`` steps with odometry and ``log.landmarks`` whose ids are all known (``>= 0``).
        If ``log.metadata.extra["odometry_covariance"]`` exists (the Victoria Park reader
        sets it), shape ``(N - 1, 3, 3)`` ordered ``(x, y, theta)``, it is each increment's
        covariance; otherwise ``diag(odometry_sigmas)²`` is.
    odometry_sigmas : tuple of 3 float
        Standard deviations of an odometry increment (x m, y m, theta rad).
    max_iterations : int
        Levenberg–Marquardt iteration limit (gtsam's tolerances are its defaults).
    initialisation : {"incremental", "odometry"}
        LM's initial values: an iSAM2 pass over the graph, ``batch_steps`` steps per update
        (:func:`incremental_values`), or dead reckoning (:func:`initial_values`).
    batch_steps : int
        Steps per iSAM2 update.

    Returns
    -------
    SmoothedSolution

    Raises
    ------
    ValueError
        If the log has no landmark observations, an observation's id is ``-1`` (unknown), or
        the odometry covariance has the wrong shape.
    """
    gtsam = require("gtsam")
    _check_landmarks(log)
    graph = build_landmark_graph(log, odometry_covariance(log, odometry_sigmas))
    start = time.perf_counter()
    if initialisation == "incremental":
        values = incremental_values(log, graph, batch_steps)
    elif initialisation == "odometry":
        values = initial_values(log)
    else:
        raise ValueError("initialisation must be 'incremental' or 'odometry', not "
                         f"{initialisation!r}")
    params = gtsam.LevenbergMarquardtParams()
    params.setMaxIterations(int(max_iterations))
    optimizer = gtsam.LevenbergMarquardtOptimizer(graph, values, params)
    result = optimizer.optimize()
    seconds = time.perf_counter() - start
    ids, xy = _landmarks_from(result, log)
    return SmoothedSolution(
        trajectory=Trajectory(log.stamps.copy(), _poses_from(result, len(log))),
        landmark_ids=ids, landmark_xy=xy, initial_error=float(graph.error(values)),
        final_error=float(graph.error(result)), iterations=int(optimizer.iterations()),
        seconds=seconds,
    )


def _check_landmarks(log: Log) -> None:
    """Raise ``ValueError`` unless the log has landmark observations, all with known ids."""
    marks = log.landmarks
    if marks is None or len(marks) == 0:
        raise ValueError("smooth_landmark_log needs landmark observations; the log has none")
    unknown = np.flatnonzero(marks.ids < 0)
    if len(unknown):
        raise ValueError(
            f"smooth_landmark_log needs known landmark ids: {len(unknown)} of {len(marks)} "
            f"observations have id -1 (first at step {marks.step[unknown[0]]}); "
            "associate them first"
        )


def odometry_covariance(log: Log, odometry_sigmas: tuple[float, float, float]) -> np.ndarray:
    """Covariance of every odometry increment, shape ``(N - 1, 3, 3)``, ordered (x, y, theta).

    ``log.metadata.extra["odometry_covariance"]`` where present, else ``diag(odometry_sigmas)²``.
    """
    stored = stored_odometry_covariance(log)
    if stored is not None:
        return stored
    sigmas = np.asarray(odometry_sigmas, dtype=float).reshape(3)
    return np.broadcast_to(np.diag(sigmas**2), (len(log.odometry), 3, 3)).copy()


def bearing_range_covariance(range_bearing_cov: np.ndarray) -> np.ndarray:
    """Reorder (range, bearing) covariances ``(M, 2, 2)`` to gtsam's (bearing, range) order."""
    swap = _RANGE_BEARING_TO_BEARING_RANGE
    return swap @ np.asarray(range_bearing_cov, dtype=float) @ swap


def build_landmark_graph(log: Log, odometry_cov: np.ndarray) -> Any:
    """The factor graph: prior on ``X(0)``, odometry between-factors, bearing-range factors.

    Parameters
    ----------
    log : Log
        With landmarks of known ids (see :func:`smooth_landmark_log`).
    odometry_cov : ndarray, shape (N - 1, 3, 3)
        Covariance of ``log.odometry[k]`` (step ``k`` -> ``k + 1``), ordered (x, y, theta).

    Returns
    -------
    gtsam.NonlinearFactorGraph
        Keys ``X(k)`` for step ``k`` and ``L(id)`` for landmark ``id``.
    """
    gtsam = require("gtsam")
    X, L = gtsam.symbol_shorthand.X, gtsam.symbol_shorthand.L
    graph = gtsam.NonlinearFactorGraph()
    prior_noise = gtsam.noiseModel.Diagonal.Sigmas(np.asarray(PRIOR_SIGMAS, dtype=float))
    graph.add(gtsam.PriorFactorPose2(X(0), gtsam.Pose2(*log.initial_pose.tolist()), prior_noise))
    for k, (increment, cov) in enumerate(zip(log.odometry.tolist(), odometry_cov)):
        graph.add(gtsam.BetweenFactorPose2(X(k), X(k + 1), gtsam.Pose2(*increment),
                                           gtsam.noiseModel.Gaussian.Covariance(cov)))
    marks = log.landmarks
    for step, landmark, rng, bearing, cov in zip(
        marks.step.tolist(), marks.ids.tolist(), marks.ranges.tolist(), marks.bearings.tolist(),
        bearing_range_covariance(marks.covariance),
    ):
        graph.add(gtsam.BearingRangeFactor2D(X(step), L(landmark), gtsam.Rot2.fromAngle(bearing),
                                             rng, gtsam.noiseModel.Gaussian.Covariance(cov)))
    return graph


def initial_values(log: Log) -> Any:
    """``gtsam.Values``: dead-reckoning poses ``X(k)``; each landmark ``L(id)`` where first seen.

    A sighting ``(r, b)`` from pose ``(x, y, theta)`` puts the landmark at
    ``(x + r cos(theta + b), y + r sin(theta + b))``, m.
    """
    gtsam = require("gtsam")
    X, L = gtsam.symbol_shorthand.X, gtsam.symbol_shorthand.L
    poses = log.dead_reckoning().poses
    values = gtsam.Values()
    for k, pose in enumerate(poses.tolist()):
        values.insert(X(k), gtsam.Pose2(*pose))
    marks = log.landmarks
    by_step = np.argsort(marks.step, kind="stable")
    ids, first = np.unique(marks.ids[by_step], return_index=True)
    first = by_step[first]
    seen_from = poses[marks.step[first]]
    heading = seen_from[:, 2] + marks.bearings[first]
    ranges = marks.ranges[first]
    xy = seen_from[:, :2] + ranges[:, None] * np.column_stack([np.cos(heading), np.sin(heading)])
    for landmark, point in zip(ids.tolist(), xy):
        values.insert(L(landmark), np.asarray(point, dtype=float))
    return values


def incremental_values(log: Log, graph: Any, batch_steps: int = 10) -> Any:
    """Initial values from iSAM2 run over ``graph`` in log order (Kaess et al. 2012).

    Every ``batch_steps`` steps the new factors (the odometry and sightings of those steps, in
    the order :func:`build_landmark_graph` added them) and new values (poses chained from the
    last estimate, landmarks where first seen) go into one ``ISAM2.update``.

    Returns
    -------
    gtsam.Values
        iSAM2's estimate of every pose and landmark.
    """
    gtsam = require("gtsam")
    X, L = gtsam.symbol_shorthand.X, gtsam.symbol_shorthand.L
    isam = gtsam.ISAM2(gtsam.ISAM2Params())
    marks, n = log.landmarks, len(log)
    first_sighting = len(log)  # factor index of landmark observation 0 (after prior + odometry)
    factors, values, seen = gtsam.NonlinearFactorGraph(), gtsam.Values(), set()
    pose = log.initial_pose.copy()
    for k in range(n):
        factors.add(graph.at(k))  # the prior (k = 0) or the odometry factor into step k
        if k:
            pose = se2.compose(pose, log.odometry[k - 1])
        values.insert(X(k), gtsam.Pose2(*pose.tolist()))
        for i in marks.at_step(k).tolist():
            factors.add(graph.at(first_sighting + i))
            if int(marks.ids[i]) not in seen:
                seen.add(int(marks.ids[i]))
                a = pose[2] + marks.bearings[i]
                values.insert(L(int(marks.ids[i])), pose[:2] + marks.ranges[i] * np.array(
                    [np.cos(a), np.sin(a)]))
        if k % batch_steps == batch_steps - 1 or k == n - 1:
            isam.update(factors, values)
            factors, values = gtsam.NonlinearFactorGraph(), gtsam.Values()
            last = isam.calculateEstimatePose2(X(k))
            pose = np.array([last.x(), last.y(), last.theta()])
    return isam.calculateEstimate()


def _poses_from(result: Any, n: int) -> np.ndarray:
    """Poses ``X(0) .. X(n - 1)`` of ``result``, shape (n, 3), theta wrapped."""
    X = require("gtsam").symbol_shorthand.X
    poses = np.array([[p.x(), p.y(), p.theta()] for p in map(result.atPose2, map(X, range(n)))])
    poses[:, 2] = se2.wrap_angle(poses[:, 2])
    return poses


def _landmarks_from(result: Any, log: Log) -> tuple[np.ndarray, np.ndarray]:
    """Ids (L,) ascending and positions (L, 2), m, of the landmarks in ``result``."""
    L = require("gtsam").symbol_shorthand.L
    ids = np.unique(log.landmarks.ids)
    xy = np.array([np.asarray(result.atPoint2(L(j)), dtype=float) for j in ids.tolist()])
    return ids.astype(np.int64), xy.reshape(-1, 2)
