"""Least-squares alignment of 2D trajectories (Umeyama 1991, restricted to the plane)."""

from __future__ import annotations

from typing import Literal

import numpy as np

Alignment = Literal["se2", "sim2", "none"]


def umeyama_2d(
    source: np.ndarray, target: np.ndarray, with_scale: bool = False
) -> tuple[np.ndarray, np.ndarray, float]:
    """Similarity transform minimising ``sum |target_i - (s R source_i + t)|^2``.

    Umeyama, "Least-squares estimation of transformation parameters between two point
    patterns", IEEE TPAMI 13(4), 1991, eqs. 34–43, in two dimensions.

    Parameters
    ----------
    source, target : ndarray, shape (N, 2)
        Corresponding points, metres.
    with_scale : bool
        Estimate the scale ``s`` too (Sim(2)); otherwise ``s = 1`` (SE(2)).

    Returns
    -------
    rotation : ndarray, shape (2, 2)
    translation : ndarray, shape (2,)
    scale : float
    """
    mu_s = source.mean(axis=0)
    mu_t = target.mean(axis=0)
    src = source - mu_s
    tgt = target - mu_t
    n = len(source)
    cov = tgt.T @ src / n
    u, d, vt = np.linalg.svd(cov)
    sign = np.eye(2)
    if np.linalg.det(u) * np.linalg.det(vt) < 0:
        sign[1, 1] = -1.0
    rotation = u @ sign @ vt
    scale = 1.0
    if with_scale:
        var_s = (src**2).sum() / n
        scale = float(np.trace(np.diag(d) @ sign) / var_s) if var_s > 0 else 1.0
    translation = mu_t - scale * rotation @ mu_s
    return rotation, translation, scale
