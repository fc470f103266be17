"""Loop / correspondence detection that triggers the global search (section 3.2).

The paper calls the global search "if the robot encounters a place for the second time but
the laser sensor cannot detect obstacles in their right location". This detector makes that
test concrete on the obstacle map of the scans at least ``min_gap`` steps old:

1. revisit: some old pose lies within ``radius`` of the current pose;
2. footprint overlap: at least ``min_footprint`` of the scan's hits fall in coarse (1 m)
   cells that old obstacles also occupy — the scan looks at an already-mapped region;
3. bad match: at most ``max_match`` of the hits land within one cell (3 x 3 neighbourhood)
   of an old obstacle cell — the scan does not land on the mapped obstacles.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from backends.pso_ga.local_search import cell_keys

#: Side of the coarse cells of the footprint test, metres.
COARSE_CELL = 1.0


@dataclass(frozen=True)
class Detection:
    """Outcome of one test.

    Attributes
    ----------
    loop : bool
        All three conditions hold.
    old_step : int
        Nearest old step (-1 if none within the radius).
    footprint : float
        Fraction of hits in coarse cells of the old map, in [0, 1].
    match : float
        Fraction of hits within one cell of an old obstacle cell, in [0, 1].
    """

    loop: bool
    old_step: int
    footprint: float
    match: float


def in_sorted(sorted_keys: np.ndarray, keys: np.ndarray) -> np.ndarray:
    """Membership of ``keys`` (any shape) in the sorted int64 array ``sorted_keys``."""
    if len(sorted_keys) == 0:
        return np.zeros(keys.shape, bool)
    pos = np.clip(np.searchsorted(sorted_keys, keys), 0, len(sorted_keys) - 1)
    return sorted_keys[pos] == keys


def neighbourhood_match(old_keys: np.ndarray, keys: np.ndarray) -> np.ndarray:
    """Whether each key has an old key among its 3 x 3 neighbour cells, shape of ``keys``."""
    hit = np.zeros(keys.shape, bool)
    for dr in (-1, 0, 1):
        for dc in (-1, 0, 1):
            hit |= in_sorted(old_keys, keys + (np.int64(dr) << np.int64(32)) + dc)
    return hit


def detect(position: np.ndarray, hits_world: np.ndarray, old_positions: np.ndarray,
           old_fine: np.ndarray, old_coarse: np.ndarray, resolution: float, *, radius: float,
           min_footprint: float, max_match: float) -> Detection:
    """Test the current scan against the old map.

    Parameters
    ----------
    position : ndarray, shape (2,)
        Current robot position, metres.
    hits_world : ndarray, shape (K, 2)
        The scan's hits in the world frame, metres.
    old_positions : ndarray, shape (T, 2)
        Positions of the old steps ``0 .. T - 1``.
    old_fine, old_coarse : ndarray of int64
        Sorted keys (:func:`~.local_search.cell_keys`) of the old obstacle cells at
        ``resolution`` and at :data:`COARSE_CELL`.
    """
    if len(old_positions) == 0 or len(hits_world) == 0:
        return Detection(False, -1, 0.0, 0.0)
    dist = np.hypot(*(old_positions - position[None, :2]).T)
    old_step = int(np.argmin(dist))
    if dist[old_step] > radius:
        return Detection(False, -1, 0.0, 0.0)
    footprint = float(in_sorted(old_coarse, cell_keys(hits_world, COARSE_CELL)).mean())
    match = float(neighbourhood_match(old_fine, cell_keys(hits_world, resolution)).mean())
    return Detection(footprint >= min_footprint and match <= max_match, old_step, footprint,
                     match)
