"""Poses of the scans between key scans, refined by matching them against the optimised keys.

The pose graph holds key scans only; the scans in between get the interpolated pose of
:func:`.frontend.interpolate_trajectory`. :func:`refine_between_keys` then matches each of
them (:class:`toolkit.scanmatch.ScanMatcher`, correlative search then point-to-line ICP)
against the submap of the optimised key scans around it, started from that interpolated
pose, and keeps the match where it succeeds inside its window. Where that match fails or
scores below ``retry_score``, it is also started from the scan before (as refined) and from
the straight line between the two key poses, and the best of the three is kept: where the
wheel odometry is wrong between two keys (freiburg-079 backing up while it counts forward),
the interpolated pose lies outside the window. It is the last step of the backend and
changes no key pose (not in gtsam's examples; ``interpolation: match``).
"""

from __future__ import annotations

import numpy as np

from backends.gtsam_pose_graph.frontend import submap
from backends.gtsam_pose_graph.matching import half_widths
from toolkit import se2
from toolkit.scanmatch import ScanMatchConfig, ScanMatcher
from toolkit.types import Scans

#: A match whose offset from the interpolated pose exceeds this fraction of the window in
#: any axis is taken as the window's edge, not the optimum, and dropped.
WINDOW_BORDER = 0.9


def refine_between_keys(scans: Scans, keys: np.ndarray, key_points: list[np.ndarray],
                        key_poses: np.ndarray, poses: np.ndarray, config: ScanMatchConfig,
                        neighbours: int = 2, min_score: float = 0.25,
                        retry_score: float | None = None,
                        lattice: np.ndarray | None = None) -> tuple[np.ndarray, int]:
    """Match every non-key scan against the optimised key scans round it.

    Parameters
    ----------
    scans : Scans
        The log's scans (N steps).
    keys : ndarray of int, shape (K,)
        Key steps, increasing.
    key_points : list of K ndarray, each (M_k, 2)
        Hit points of each key scan in its robot frame, m.
    key_poses : ndarray, shape (K, 3)
        Optimised key poses, world frame.
    poses : ndarray, shape (N, 3)
        Interpolated pose of every step (key steps at their key poses).
    config : ScanMatchConfig
        The matcher; its window should cover the interpolation error: a few cm, and in
        heading the turns the wheel odometry misses between keys (up to 18.5 degrees on
        freiburg-079).
    neighbours : int
        Key scans on either side of the interval that make up its submap.
    min_score : float
        Lowest accepted match score (mean likelihood, 0..1).
    retry_score : float, optional
        A match from the interpolated pose that fails or scores below this is retried from
        the previous scan's (refined) pose and from the key-to-key line (see the module
        docstring); None: no retries.
    lattice : ndarray, shape (2,), optional
        Offset of the submaps' downsampling lattice, in cells (:func:`.frontend.submap`).

    Returns
    -------
    poses : ndarray, shape (N, 3)
        Refined copy of ``poses``.
    refined : int
        Number of scans whose match was kept.
    """
    out = np.array(poses, dtype=float, copy=True)
    limit = WINDOW_BORDER * half_widths(config)
    refined = 0
    for a in range(len(keys) - 1):
        inner = np.arange(keys[a] + 1, keys[a + 1])
        if len(inner) == 0:
            continue
        members = np.arange(max(0, a - neighbours + 1), min(len(keys), a + neighbours + 1))
        reference = submap(key_points, key_poses, members, np.zeros(3), config.resolution,
                           lattice)
        if len(reference) < config.min_points:
            continue
        matcher = ScanMatcher(reference, config)
        motion = se2.between(key_poses[a], key_poses[a + 1])
        for k in inner:
            query = scans.points(int(k))
            if len(query) < config.min_points:
                continue
            guesses = [out[k]]
            if retry_score is not None:
                line = (k - keys[a]) / (keys[a + 1] - keys[a]) * motion
                guesses += [out[k - 1], se2.compose(key_poses[a], line)]
            best = None
            for guess in guesses:
                match = matcher.match(query, guess)
                offset = np.abs(se2.between(guess, match.pose))
                if (match.ok and match.score >= min_score and np.all(offset <= limit)
                        and (best is None or match.score > best.score)):
                    best = match
                if best is not None and (retry_score is None or best.score >= retry_score):
                    break
            if best is not None:
                out[k] = best.pose
                refined += 1
    return out, refined
