"""Least-squares alignment of 2D trajectories (Umeyama 1991, restricted to the plane).

:func:`umeyama_2d` estimates the similarity that maps estimated positions onto reference
positions; :func:`apply_similarity` applies it to whole ``(x, y, theta)`` poses the way evo's
``PosePath3D.align`` does (Grupp, evo): positions are scaled, rotated and shifted, headings are
rotated. :class:`EvaluationError` is the one error the evaluation layer raises on purpose.
"""

from __future__ import annotations

import logging
from typing import Literal

import numpy as np

from toolkit import se2
from toolkit.errors import SlamkitError
from toolkit.types import Trajectory

logger = logging.getLogger(__name__)

Alignment = Literal["se2", "sim2", "none"]
ALIGNMENTS: tuple[str, ...] = ("se2", "sim2", "none")


class EvaluationError(SlamkitError, ValueError):
    """Trajectories cannot be compared (length mismatch, no pairs, no common stamps, ...).

    A :class:`ValueError` too, so callers that catch ``ValueError`` keep working.
    """


def umeyama_2d(
    source: np.ndarray, target: np.ndarray, with_scale: bool = False
) -> tuple[np.ndarray, np.ndarray, float]:
    """Similarity transform minimising ``sum |target_i - (s R source_i + t)|^2``.

    Umeyama, "Least-squares estimation of transformation parameters between two point
    patterns", IEEE TPAMI 13(4), 1991, eqs. 34–43, in two dimensions. ``R`` is always a proper
    rotation (``det R = +1``, the sign matrix ``S`` of eq. 43); when the points have no spread
    (all source or all target points equal) the rotation is undetermined and the identity is
    returned.

    Parameters
    ----------
    source, target : ndarray, shape (N, 2)
        Corresponding points, metres. ``N >= 1``.
    with_scale : bool
        Estimate the scale ``s`` too (Sim(2)); otherwise ``s = 1`` (SE(2)).

    Returns
    -------
    rotation : ndarray, shape (2, 2)
    translation : ndarray, shape (2,)
        Metres.
    scale : float
    """
    source = np.asarray(source, dtype=float)
    target = np.asarray(target, dtype=float)
    if source.shape != target.shape or source.ndim != 2 or source.shape[1] != 2:
        raise EvaluationError(f"need two (N, 2) point sets, got {source.shape}, {target.shape}")
    n = len(source)
    if n == 0:
        raise EvaluationError("cannot align empty point sets")
    # Rows (2, N) keep every reduction on contiguous memory: ~10x faster for 10^5 points.
    src = np.ascontiguousarray(source.T)
    tgt = np.ascontiguousarray(target.T)
    mu_s = src.mean(axis=1)  # eq. 34
    mu_t = tgt.mean(axis=1)  # eq. 35
    # Rounding leaves ~eps * |coordinates| of spread in a point set that has none.
    noise = 16 * np.finfo(float).eps * np.abs(src).max() * np.abs(tgt).max()
    src -= mu_s[:, None]
    tgt -= mu_t[:, None]
    cov = tgt @ src.T / n  # eq. 38
    u, d, vt = np.linalg.svd(cov)
    if d[0] <= noise:
        logger.warning("degenerate point sets (no spread): alignment rotation set to identity")
        u, d, vt = np.eye(2), np.zeros(2), np.eye(2)
    sign = np.eye(2)  # eq. 43
    if np.linalg.det(u) * np.linalg.det(vt) < 0:
        sign[1, 1] = -1.0
    rotation = u @ sign @ vt  # eq. 40
    scale = 1.0
    if with_scale:
        var_s = np.vdot(src, src) / n  # eq. 36
        scale = float(np.trace(np.diag(d) @ sign) / var_s) if var_s > 0 else 1.0  # eq. 42
    translation = mu_t - scale * rotation @ mu_s  # eq. 41
    return rotation, translation, scale


def apply_similarity(
    poses: np.ndarray, rotation: np.ndarray, translation: np.ndarray, scale: float = 1.0
) -> np.ndarray:
    """Left-apply ``(s, R, t)`` to poses: ``p -> s R p + t`` and ``theta -> theta + angle(R)``.

    Parameters
    ----------
    poses : ndarray, shape (N, 3)
        ``(x, y, theta)``, metres and radians.
    rotation : ndarray, shape (2, 2)
    translation : ndarray, shape (2,)
    scale : float

    Returns
    -------
    ndarray, shape (N, 3)
        Transformed poses, theta wrapped to ``[-pi, pi)``.
    """
    poses = np.asarray(poses, dtype=float)
    out = np.empty_like(poses)
    out[:, :2] = poses[:, :2] @ (scale * rotation).T + translation
    out[:, 2] = se2.wrap_angle(poses[:, 2] + np.arctan2(rotation[1, 0], rotation[0, 0]))
    return out


def estimate_alignment(
    reference_xy: np.ndarray, estimate_xy: np.ndarray, method: Alignment = "se2"
) -> tuple[np.ndarray, np.ndarray, float]:
    """The similarity ``(R, t, s)`` that aligns estimated onto reference positions.

    Parameters
    ----------
    reference_xy, estimate_xy : ndarray, shape (N, 2)
        Index-matched positions, metres.
    method : {"se2", "sim2", "none"}
        Rigid (Umeyama without scale), similarity (with scale), or the identity.

    Returns
    -------
    rotation : ndarray, shape (2, 2)
    translation : ndarray, shape (2,)
    scale : float
        1.0 unless ``method == "sim2"``.
    """
    if method not in ALIGNMENTS:
        raise EvaluationError(f"unknown alignment {method!r}; expected one of {ALIGNMENTS}")
    if method == "none":
        return np.eye(2), np.zeros(2), 1.0
    rotation, translation, scale = umeyama_2d(
        estimate_xy, reference_xy, with_scale=method == "sim2"
    )
    logger.debug("alignment %s: R=%s t=%s s=%.6g", method, rotation.tolist(), translation, scale)
    return rotation, translation, scale


def align_trajectory(
    reference: Trajectory, estimate: Trajectory, method: Alignment = "se2"
) -> Trajectory:
    """The estimate aligned onto the reference (for plotting and for ATE).

    Parameters
    ----------
    reference, estimate : Trajectory
        Index-matched, same length.
    method : {"se2", "sim2", "none"}

    Returns
    -------
    Trajectory
        The estimate's stamps with aligned poses.
    """
    check_same_length(reference, estimate)
    transform = estimate_alignment(reference.xy, estimate.xy, method)
    return Trajectory(estimate.stamps, apply_similarity(estimate.poses, *transform))


def check_same_length(reference: Trajectory, estimate: Trajectory) -> None:
    """Raise :class:`EvaluationError` unless both trajectories have the same, non-zero length."""
    if len(reference) != len(estimate):
        raise EvaluationError(
            f"reference has {len(reference)} poses, estimate {len(estimate)}: index-matched "
            "metrics need equal lengths (associate by time stamps first)"
        )
    if len(reference) == 0:
        raise EvaluationError("cannot evaluate empty trajectories")
