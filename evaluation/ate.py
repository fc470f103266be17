"""Absolute trajectory error (ATE) of index-matched 2D trajectories.

Sturm et al., "A benchmark for the evaluation of RGB-D SLAM systems", IROS 2012, Sec. VI-B:
align the estimate to the reference by least squares (Umeyama 1991), then take statistics of
the per-pose position error ``|p_ref_i - (s R p_est_i + t)|``. The numbers match evo's APE
(Grupp, evo: ``metrics.APE`` with ``PoseRelation.translation_part`` after
``traj_est.align(traj_ref, correct_scale=...)``) and, for the heading,
``PoseRelation.rotation_angle_rad``, whose angle for planar poses is the wrapped heading
difference ``|wrap(theta_ref - theta_aligned)|``.

Vectorised: 10^5 poses take a few milliseconds (see :mod:`evaluation.benchmark`).
"""

from __future__ import annotations

import logging
from dataclasses import dataclass

import numpy as np

from evaluation.align import Alignment, check_same_length, estimate_alignment
from toolkit import se2
from toolkit.types import Trajectory

logger = logging.getLogger(__name__)


@dataclass(frozen=True)
class AteResult:
    """Statistics of the absolute trajectory error.

    Attributes
    ----------
    rmse, mean, median, max, std : float
        Of the translation error per pose, metres. ``std`` is the population standard
        deviation (``ddof=0``), as in evo.
    rot_rmse : float
        RMS of the wrapped heading error after alignment, radians.
    n : int
        Number of pose pairs.
    alignment : str
        ``"se2"``, ``"sim2"`` or ``"none"``.
    scale : float
        Scale applied to the estimate (1.0 unless ``alignment == "sim2"``).
    """

    rmse: float
    mean: float
    median: float
    max: float
    std: float
    rot_rmse: float
    n: int
    alignment: str
    scale: float

    def as_dict(self) -> dict[str, float]:
        """The metrics as flat ``ate_*`` keys (metres; ``ate_rot_rmse`` in radians)."""
        return {
            "ate_rmse": self.rmse,
            "ate_mean": self.mean,
            "ate_median": self.median,
            "ate_max": self.max,
            "ate_std": self.std,
            "ate_rot_rmse": self.rot_rmse,
        }


def ate_errors(
    reference: Trajectory, estimate: Trajectory, align: Alignment = "se2"
) -> tuple[np.ndarray, np.ndarray, float]:
    """Per-pose ATE errors, for plots and custom statistics.

    Parameters
    ----------
    reference, estimate : Trajectory
        Index-matched, same length ``N``.
    align : {"se2", "sim2", "none"}
        Alignment of the estimate onto the reference before comparing.

    Returns
    -------
    trans : ndarray, shape (N,)
        Position error per pose, metres.
    rot : ndarray, shape (N,)
        Absolute wrapped heading error per pose, radians, in ``[0, pi]``.
    scale : float
        Scale of the alignment.
    """
    check_same_length(reference, estimate)
    rotation, translation, scale = estimate_alignment(reference.xy, estimate.xy, align)
    # Rows (3, N): contiguous 1-D arithmetic, the fast layout for 10^5 poses.
    ref = np.ascontiguousarray(reference.poses.T)
    est = np.ascontiguousarray(estimate.poses.T)
    diff = (scale * rotation) @ est[:2] + (translation[:, None] - ref[:2])
    trans = np.sqrt(diff[0] * diff[0] + diff[1] * diff[1])
    # evo left-multiplies the alignment: aligned heading = theta_est + angle(R).
    heading = est[2] + (np.arctan2(rotation[1, 0], rotation[0, 0]) - ref[2])
    rot = np.abs(se2.wrap_angle(heading))
    return trans, rot, scale


def _median(values: np.ndarray) -> float:
    """``np.median`` of a finite 1-D array by one partition (np.median partitions twice)."""
    k = len(values) // 2
    part = np.partition(values, k)
    if len(values) % 2:
        return float(part[k])
    return float((part[:k].max() + part[k]) / 2.0)


def ate(reference: Trajectory, estimate: Trajectory, align: Alignment = "se2") -> AteResult:
    """Absolute trajectory error of an estimate against a reference (Sturm et al. 2012).

    Parameters
    ----------
    reference, estimate : Trajectory
        Index-matched, same length ``N >= 1`` (use :func:`evaluation.association.associate`
        first for trajectories sampled at different times).
    align : {"se2", "sim2", "none"}
        ``"se2"``: rigid least-squares alignment (Umeyama 1991 without scale); ``"sim2"``:
        with scale, for monocular-like scale drift; ``"none"``: compare in the given frames.

    Returns
    -------
    AteResult

    Raises
    ------
    EvaluationError
        (a ``ValueError``) if the lengths differ, a trajectory is empty or ``align`` is unknown.
    """
    trans, rot, scale = ate_errors(reference, estimate, align)
    sq = trans * trans
    result = AteResult(
        rmse=float(np.sqrt(sq.mean())),
        mean=float(trans.mean()),
        median=_median(trans),
        max=float(trans.max()),
        std=float(trans.std()),
        rot_rmse=float(np.sqrt((rot * rot).mean())),
        n=len(trans),
        alignment=align,
        scale=float(scale),
    )
    logger.debug("ATE (%s) over %d poses: rmse %.6g m", align, result.n, result.rmse)
    return result
