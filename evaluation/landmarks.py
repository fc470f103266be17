"""Landmark map metrics: how many landmarks, and how far they are from the reference ones.

The estimated landmarks are moved into the reference frame with the same alignment as ATE
(the trajectory's), then paired one-to-one with the reference landmarks by a minimum-cost
assignment (Hungarian method, scipy's ``linear_sum_assignment``) on their distances; pairs
farther apart than the match radius do not count.
"""

from __future__ import annotations

import numpy as np
from scipy.optimize import linear_sum_assignment

from evaluation.align import apply_similarity, estimate_alignment
from toolkit.types import Log

#: ``metadata.extra`` keys holding a log's reference landmarks, (L, 2) lists of [x, y].
REFERENCE_KEYS = ("landmarks_true", "reference_landmarks")


def reference_landmarks(log: Log) -> np.ndarray | None:
    """The log's reference landmark positions, shape (L, 2), metres, or None.

    ``landmarks_true`` (the simulator's exact positions) or ``reference_landmarks`` (Victoria
    Park's batch-smoothed map, ``toolkit.landmarks.smoother``).
    """
    for key in REFERENCE_KEYS:
        if key in log.metadata.extra:
            return np.asarray(log.metadata.extra[key], dtype=float).reshape(-1, 2)
    return None


def landmark_metrics(log: Log, trajectory, landmarks: np.ndarray, match_radius: float = 1.0,
                     align: str = "se2") -> dict[str, float]:
    """Landmark count and position error of an estimated landmark map.

    Parameters
    ----------
    log : Log
    trajectory : Trajectory
        The estimate's trajectory (its alignment to ``log.reference`` moves the landmarks).
    landmarks : ndarray, shape (L, 2)
        Estimated landmark positions, metres.
    match_radius : float
        Pairs farther apart than this after alignment are unmatched, metres.
    align : {"se2", "sim2", "none"}

    Returns
    -------
    dict
        ``landmark_count``; where the log has reference landmarks and a reference trajectory
        also ``landmarks_reference`` (their number), ``landmarks_matched`` and
        ``landmark_rmse`` (m, over the matched pairs; NaN if none matched).
    """
    landmarks = np.asarray(landmarks, dtype=float).reshape(-1, 2)
    out: dict[str, float] = {"landmark_count": float(len(landmarks))}
    ref = reference_landmarks(log)
    if ref is None or log.reference is None:
        return out
    rotation, translation, scale = estimate_alignment(log.reference.xy, trajectory.xy, align)
    moved = apply_similarity(np.column_stack([landmarks, np.zeros(len(landmarks))]), rotation,
                             translation, scale)[:, :2]
    out["landmarks_reference"] = float(len(ref))
    dist = np.linalg.norm(ref[:, None, :] - moved[None, :, :], axis=-1)
    rows, cols = linear_sum_assignment(np.where(dist < match_radius, dist, 1e6)) \
        if dist.size else (np.zeros(0, int), np.zeros(0, int))
    matched = dist[rows, cols][dist[rows, cols] < match_radius]
    out["landmarks_matched"] = float(len(matched))
    out["landmark_rmse"] = float(np.sqrt(np.mean(matched**2))) if len(matched) else float("nan")
    return out
