"""What a scan match returns: :class:`MatchResult`, and the helpers every stage shares."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from toolkit.scanmatch.config import ScanMatchConfig


@dataclass(frozen=True, eq=False)
class MatchResult:
    """The relative pose found by a scan match.

    Attributes
    ----------
    pose : ndarray, shape (3,)
        ``(x, y, theta)`` of the query scan's robot frame in the reference frame, metres and
        radians (theta wrapped to ``[-pi, pi)``).
    covariance : ndarray, shape (3, 3)
        Uncertainty of ``pose``, m^2 / rad^2, ordered ``(x, y, theta)``; symmetric positive
        definite.
    score : float
        In ``[0, 1]``: the mean likelihood of the query points at ``pose`` (1 = every point
        on a reference point).
    ok : bool
        False when there were too few points or the match is degenerate; ``pose`` then
        equals the guess.
    iterations : int
        ICP iterations used (0 without ICP).
    """

    pose: np.ndarray
    covariance: np.ndarray
    score: float
    ok: bool
    iterations: int = 0


def window_covariance(config: ScanMatchConfig) -> np.ndarray:
    """The search window as a covariance (3, 3): what is known without a match."""
    return np.diag([max(config.window_xy, config.resolution) ** 2] * 2
                   + [max(config.window_theta, 1e-3) ** 2])


def failed(guess: np.ndarray, config: ScanMatchConfig) -> MatchResult:
    """``ok=False`` result: the guess, with the search window as its covariance."""
    pose = np.asarray(guess, dtype=float).reshape(3).copy()
    return MatchResult(pose, window_covariance(config), 0.0, False, 0)


def usable_hits(points: np.ndarray, max_range: float | None = None) -> np.ndarray:
    """Finite points (M', 2), optionally only those within ``max_range`` of the origin (m)."""
    pts = np.asarray(points, dtype=float).reshape(-1, 2)
    keep = np.all(np.isfinite(pts), axis=1)
    if max_range is not None:
        keep &= np.hypot(pts[:, 0], pts[:, 1]) <= max_range
    return np.ascontiguousarray(pts[keep])
