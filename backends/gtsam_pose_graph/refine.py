"""Poses of the scans between key scans, refined by matching them against the optimised keys.

The pose graph holds key scans only; the scans in between get the interpolated pose of
:func:`.frontend.interpolate_trajectory`. :func:`refine_between_keys` then matches each of
them (:class:`toolkit.scanmatch.ScanMatcher`, correlative search then point-to-line ICP)
against the submap of the optimised key scans around it, started from that interpolated
pose, and keeps the match where it succeeds inside its window. It is the last step of the
backend and changes no key pose (not in gtsam's examples; ``interpolation: match``).
"""

from __future__ import annotations

import numpy as np

from backends.gtsam_pose_graph.frontend import submap
from toolkit import se2
from toolkit.scanmatch import ScanMatchConfig, ScanMatcher
from toolkit.types import Scans

#: A match whose offset from the interpolated pose exceeds this fraction of the window in
#: any axis is taken as the window's edge, not the optimum, and dropped.
WINDOW_BORDER = 0.9


def refine_between_keys(scans: Scans, keys: np.ndarray, key_points: list[np.ndarray],
                        key_poses: np.ndarray, poses: np.ndarray, config: ScanMatchConfig,
                        neighbours: int = 2, min_score: float = 0.25
                        ) -> tuple[np.ndarray, int]:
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
        The matcher; its window should cover the interpolation error (a few cm).
    neighbours : int
        Key scans on either side of the interval that make up its submap.
    min_score : float
        Lowest accepted match score (mean likelihood, 0..1).

    Returns
    -------
    poses : ndarray, shape (N, 3)
        Refined copy of ``poses``.
    refined : int
        Number of scans whose match was kept.
    """
    out = np.array(poses, dtype=float, copy=True)
    limit = WINDOW_BORDER * np.array([config.window_xy, config.window_xy, config.window_theta])
    refined = 0
    for a in range(len(keys) - 1):
        inner = np.arange(keys[a] + 1, keys[a + 1])
        if len(inner) == 0:
            continue
        members = np.arange(max(0, a - neighbours + 1), min(len(keys), a + neighbours + 1))
        reference = submap(key_points, key_poses, members, np.zeros(3), config.resolution)
        if len(reference) < config.min_points:
            continue
        matcher = ScanMatcher(reference, config)
        for k in inner:
            query = scans.points(int(k))
            if len(query) < config.min_points:
                continue
            match = matcher.match(query, out[k])
            offset = np.abs(se2.between(out[k], match.pose))
            if match.ok and match.score >= min_score and np.all(offset <= limit):
                out[k] = match.pose
                refined += 1
    return out, refined
