"""Relative pose error (RPE) of index-matched 2D trajectories.

Sturm et al., "A benchmark for the evaluation of RGB-D SLAM systems", IROS 2012, eq. 1:
``E_ij = (Q_i^-1 Q_j)^-1 (P_i^-1 P_j)`` for pose pairs ``(i, j)`` a fixed distance apart, in
SE(2). The pair selection reproduces evo's exactly (Grupp, evo, ``core/filters.py``), so the
numbers equal evo's ``metrics.RPE`` (``translation_part`` and ``rotation_angle_rad``):

* ``unit="frames"``: ``filter_pairs_by_index`` — consecutive pairs ``(0, d), (d, 2d), ...``,
  or with ``all_pairs`` every ``(i, i + d)``.
* ``unit="m"``: ``filter_pairs_by_path`` on the positions of the trajectory named by
  ``pairs_from``: the **reference** by default (evo's ``pairs_from_reference=True``), so every
  backend is scored on the same pairs; ``"estimate"`` gives evo's own default. Consecutive: walk the path summing step lengths, close a
  pair as soon as the running sum reaches ``delta`` and restart the sum from zero (the
  overshoot is dropped). All pairs: for every ``i`` the ``j > i`` whose accumulated path from
  ``i`` is closest to ``delta`` (first on ties), kept only if within ``0.1 * delta`` (evo's
  ``rel_delta_tol``).
"""

from __future__ import annotations

import logging
from dataclasses import dataclass
from typing import Literal

import numpy as np

from evaluation.align import EvaluationError, check_same_length
from toolkit import se2
from toolkit.types import Trajectory

logger = logging.getLogger(__name__)

REL_DELTA_TOL = 0.1
"""evo's ``RPE(rel_delta_tol=0.1)``: all-pairs tolerance as a fraction of ``delta``."""


@dataclass(frozen=True)
class RpeResult:
    """Statistics of the relative pose error.

    Attributes
    ----------
    trans_rmse, trans_mean, trans_median, trans_max : float
        Of the translation part of ``E_ij``, metres.
    rot_rmse : float
        RMS of the wrapped heading part of ``E_ij``, radians.
    n_pairs : int
        Number of pose pairs compared.
    """

    trans_rmse: float
    trans_mean: float
    trans_median: float
    trans_max: float
    rot_rmse: float
    n_pairs: int

    def as_dict(self) -> dict[str, float]:
        """The metrics as flat ``rpe_*`` keys (metres; ``rpe_rot_rmse`` in radians)."""
        return {
            "rpe_trans_rmse": self.trans_rmse,
            "rpe_trans_mean": self.trans_mean,
            "rpe_trans_median": self.trans_median,
            "rpe_trans_max": self.trans_max,
            "rpe_rot_rmse": self.rot_rmse,
        }


def pairs_by_index(n: int, delta: int, all_pairs: bool = False) -> tuple[np.ndarray, np.ndarray]:
    """Index pairs ``delta`` frames apart, as evo's ``filter_pairs_by_index``.

    Parameters
    ----------
    n : int
        Number of poses.
    delta : int
        Frame distance, ``>= 1``.
    all_pairs : bool
        Every ``(i, i + delta)`` instead of non-overlapping consecutive pairs.

    Returns
    -------
    i, j : ndarray of int, shape (M,)
    """
    if all_pairs:
        i = np.arange(max(n - delta, 0))
        return i, i + delta
    ids = np.arange(0, n, delta)
    return ids[:-1], ids[1:]


def step_lengths(xy: np.ndarray) -> np.ndarray:
    """Lengths of the steps between consecutive positions, evaluated as evo's walk does.

    evo's consecutive filter sums ``np.linalg.norm(p_i - p_{i-1})`` of 3-vectors, which numpy
    evaluates through BLAS ``ddot`` (fused multiply-add on most CPUs). A stacked ``matmul`` of
    the same zero-padded 3-vectors goes through the same kernel, so the running sums, and the
    pairs they close, agree to the last bit.

    Parameters
    ----------
    xy : ndarray, shape (N, 2)

    Returns
    -------
    ndarray, shape (N - 1,)
        Metres.
    """
    d = np.zeros((max(len(xy) - 1, 0), 3))
    d[:, :2] = xy[1:] - xy[:-1]
    return np.sqrt(np.matmul(d[:, None, :], d[:, :, None])[:, 0, 0])


def _consecutive_path_ids(xy: np.ndarray, delta: float) -> np.ndarray:
    """Pair boundaries of evo's consecutive ``filter_pairs_by_path`` walk, shape (K,).

    Sequential by nature (the running sum restarts at every boundary, so no cumulative sum
    reproduces its rounding). The same float additions as evo's loop, over precomputed step
    lengths: exact, and ~5 ms per 10^5 poses, far faster than a numpy call per pair.
    """
    ids = [0]
    current = 0.0
    for k, step in enumerate(step_lengths(xy).tolist(), start=1):
        current += step
        if current >= delta:
            ids.append(k)
            current = 0.0
    return np.asarray(ids)


def _all_path_pairs(xy: np.ndarray, delta: float, tol: float) -> tuple[np.ndarray, np.ndarray]:
    """evo's all-pairs ``filter_pairs_by_path``: per ``i``, the ``j`` closest to ``delta``."""
    diff = xy[:-1] - xy[1:]
    dist = np.concatenate([[0.0], np.cumsum(np.sqrt(diff[:, 0] ** 2 + diff[:, 1] ** 2))])
    n = len(dist)
    i = np.arange(n - 1)
    # evo takes argmin_j |(dist_j - dist_i) - delta| over j > i; the minimum sits where the
    # sorted ``dist`` crosses ``dist_i + delta``. Check the neighbours of that crossing with
    # evo's own arithmetic, each moved to the first index of its run of equal distances
    # (argmin's first-on-ties), and take the first smallest.
    cross = np.searchsorted(dist, dist[i] + delta, side="left")
    cand = np.clip(cross[:, None] + np.arange(-2, 2), (i + 1)[:, None], n - 1)
    cand = np.maximum(np.searchsorted(dist, dist[cand], side="left"), (i + 1)[:, None])
    gap = np.abs((dist[cand] - dist[i][:, None]) - delta)
    best = np.argmin(gap, axis=1)
    j = cand[i, best]
    keep = gap[i, best] <= tol
    return i[keep], j[keep]


def pairs_by_path(
    xy: np.ndarray, delta: float, tol: float = 0.0, all_pairs: bool = False
) -> tuple[np.ndarray, np.ndarray]:
    """Index pairs a path length ``delta`` apart, as evo's ``filter_pairs_by_path``.

    Parameters
    ----------
    xy : ndarray, shape (N, 2)
        Positions along the path, metres.
    delta : float
        Path distance, metres, ``>= 0``.
    tol : float
        Absolute tolerance on the path distance, metres (all-pairs mode only, as in evo).
    all_pairs : bool

    Returns
    -------
    i, j : ndarray of int, shape (M,)
    """
    xy = np.asarray(xy, dtype=float)
    if len(xy) < 2:
        return np.zeros(0, dtype=int), np.zeros(0, dtype=int)
    if all_pairs:
        return _all_path_pairs(xy, delta, tol)
    ids = _consecutive_path_ids(xy, delta)
    return ids[:-1], ids[1:]


def select_pairs(
    trajectory: Trajectory, delta: float, unit: str, all_pairs: bool
) -> tuple[np.ndarray, np.ndarray]:
    """The RPE pairs evo would choose on ``trajectory``; validates ``delta`` and ``unit``."""
    if unit == "frames":
        if delta < 1 or float(delta) != int(delta):
            raise EvaluationError(f"frame delta must be a positive integer, got {delta}")
        i, j = pairs_by_index(len(trajectory), int(delta), all_pairs)
    elif unit == "m":
        if not np.isfinite(delta) or delta < 0:
            raise EvaluationError(f"path delta must be a non-negative distance, got {delta}")
        i, j = pairs_by_path(trajectory.xy, float(delta), REL_DELTA_TOL * delta, all_pairs)
    else:
        raise EvaluationError(f"unknown delta unit {unit!r}; expected 'frames' or 'm'")
    if len(i) == 0:
        raise EvaluationError(
            f"delta = {delta} ({unit}) gives no pose pairs among {len(trajectory)} poses; "
            "try a smaller delta"
        )
    return i, j


def rpe_errors(
    reference: Trajectory, estimate: Trajectory, i: np.ndarray, j: np.ndarray
) -> np.ndarray:
    """Relative error poses ``E_ij`` of the given pairs (Sturm et al. 2012, eq. 1).

    Parameters
    ----------
    reference, estimate : Trajectory
        Index-matched.
    i, j : ndarray of int, shape (M,)

    Returns
    -------
    ndarray, shape (M, 3)
        ``(x, y, theta)`` of each error pose; theta wrapped to ``[-pi, pi)``.
    """
    q_rel = se2.between(reference.poses[i], reference.poses[j])
    p_rel = se2.between(estimate.poses[i], estimate.poses[j])
    return se2.between(q_rel, p_rel)


def rpe(
    reference: Trajectory,
    estimate: Trajectory,
    delta: float = 1.0,
    unit: Literal["frames", "m"] = "frames",
    all_pairs: bool = False,
    pairs_from: Literal["reference", "estimate"] = "reference",
) -> RpeResult:
    """Relative pose error of an estimate against a reference (Sturm et al. 2012).

    Parameters
    ----------
    reference, estimate : Trajectory
        Index-matched, same length.
    delta : float
        Pair distance: frames (a positive integer) or metres of path.
    unit : {"frames", "m"}
    all_pairs : bool
        Use every pair at distance ``delta`` rather than consecutive, non-overlapping ones.
    pairs_from : {"reference", "estimate"}
        Whose path picks the metre-spaced pairs. ``"reference"`` (evo's
        ``pairs_from_reference=True``) scores every backend on the same pairs.

    Returns
    -------
    RpeResult

    Raises
    ------
    EvaluationError
        (a ``ValueError``) for mismatched lengths, a bad ``delta`` or ``unit``, or no pairs.
    """
    check_same_length(reference, estimate)
    if pairs_from not in ("reference", "estimate"):
        raise EvaluationError(f"pairs_from must be 'reference' or 'estimate', got {pairs_from!r}")
    chooser = reference if pairs_from == "reference" else estimate
    i, j = select_pairs(chooser, delta, unit, all_pairs)
    err = rpe_errors(reference, estimate, i, j)
    trans = np.sqrt(err[:, 0] ** 2 + err[:, 1] ** 2)
    rot = err[:, 2]
    result = RpeResult(
        trans_rmse=float(np.sqrt(np.mean(trans**2))),
        trans_mean=float(trans.mean()),
        trans_median=float(np.median(trans)),
        trans_max=float(trans.max()),
        rot_rmse=float(np.sqrt(np.mean(rot**2))),
        n_pairs=len(i),
    )
    logger.debug("RPE delta=%s %s: %d pairs, rmse %.6g m", delta, unit, len(i), result.trans_rmse)
    return result
