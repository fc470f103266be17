"""Pareto combination of the two fitnesses of section 3.2.3, and q-tournaments (3.2.7).

Objectives are maximised. Rank 0 is the non-dominated front; rank r the front that is
non-dominated once ranks 0 .. r-1 are removed.
"""

from __future__ import annotations

import numpy as np


def dominates(a: np.ndarray, b: np.ndarray) -> bool:
    """Whether objective vector ``a`` dominates ``b`` (>= everywhere, > somewhere)."""
    return bool(np.all(a >= b) and np.any(a > b))


def nondominated_ranks(objectives: np.ndarray) -> np.ndarray:
    """Front index of every individual.

    Parameters
    ----------
    objectives : ndarray, shape (P, K)
        K objectives to maximise per individual.

    Returns
    -------
    ndarray of int, shape (P,)
        0 for the non-dominated front, 1 for the next, ...
    """
    obj = np.asarray(objectives, dtype=float)
    ge = np.all(obj[:, None, :] >= obj[None, :, :], axis=2)
    gt = np.any(obj[:, None, :] > obj[None, :, :], axis=2)
    dom = ge & gt  # dom[i, j]: i dominates j
    ranks = np.full(len(obj), -1)
    remaining = np.ones(len(obj), bool)
    front = 0
    while remaining.any():
        dominated = (dom[remaining][:, remaining]).any(axis=0)
        idx = np.flatnonzero(remaining)[~dominated]
        ranks[idx] = front
        remaining[idx] = False
        front += 1
    return ranks


def scalar_order(objectives: np.ndarray, combine: str) -> np.ndarray:
    """A "lower is better" key: Pareto rank (ties broken by the objective sum), or minus the
    weighted sum when ``combine == "weighted_sum"``. Shape (P,)."""
    obj = np.asarray(objectives, dtype=float)
    total = obj.sum(axis=1)
    if combine == "weighted_sum":
        return -total
    ranks = nondominated_ranks(obj).astype(float)
    spread = np.ptp(total) + 1.0
    return ranks + 0.5 * (total.max() - total) / spread


def tournament(keys: np.ndarray, count: int, q: int, rng: np.random.Generator) -> np.ndarray:
    """``count`` winners of tournaments of ``q`` drawn with replacement; lowest key wins.

    Returns
    -------
    ndarray of int, shape (count,)
        Indices into ``keys``.
    """
    keys = np.asarray(keys, dtype=float)
    entrants = rng.integers(0, len(keys), size=(count, q))
    best = np.argmin(keys[entrants], axis=1)
    return entrants[np.arange(count), best]
