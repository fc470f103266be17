"""Data association of point-landmark observations: χ²-gated nearest neighbour and JCBB.

* :func:`nearest_neighbour` — individual compatibility: each observation pairs with the
  landmark of smallest Mahalanobis distance inside the χ² gate, one observation per landmark,
  closest pairs first (Bar-Shalom & Fortmann, *Tracking and Data Association*, 1988; the
  ICNN of Neira & Tardós 2001).
* :func:`joint_compatibility` — Neira & Tardós, "Data association in stochastic mapping using
  the joint compatibility test", IEEE T-RA 17(6), 2001: branch and bound over pairings for the
  hypothesis with the most pairings whose *joint* innovation passes the χ² test of its
  dimension (ties broken by the smaller joint distance).

Both return, per observation, the index of its landmark or ``-1`` (unpaired).
"""

from __future__ import annotations

from collections.abc import Callable, Sequence

import numpy as np
from scipy.stats import chi2

#: Pairings of a hypothesis: ``(observation, landmark)`` index pairs.
Pairs = Sequence[tuple[int, int]]


def gate(probability: float, dof: int = 2) -> float:
    """The χ² threshold that a correct pairing of ``dof`` dimensions passes with ``probability``."""
    return float(chi2.ppf(probability, dof))


def mahalanobis_sq(innovation: np.ndarray, covariance: np.ndarray) -> np.ndarray:
    """Squared Mahalanobis distances ``ν^T S^-1 ν``.

    Parameters
    ----------
    innovation : ndarray, shape (..., 2)
    covariance : ndarray, shape (..., 2, 2)

    Returns
    -------
    ndarray, shape (...)
    """
    solved = np.linalg.solve(covariance, innovation[..., None])[..., 0]
    return np.einsum("...i,...i->...", innovation, solved)


def nearest_neighbour(d2: np.ndarray, threshold: float) -> np.ndarray:
    """Pair observations with landmarks by smallest Mahalanobis distance inside the gate.

    Parameters
    ----------
    d2 : ndarray, shape (M, L)
        Squared Mahalanobis distance of observation ``i`` to landmark ``j``.
    threshold : float
        χ² gate (:func:`gate`).

    Returns
    -------
    ndarray of int, shape (M,)
        Landmark index per observation, ``-1`` where none is inside the gate or every
        candidate went to a closer observation.
    """
    m, n = d2.shape
    out = np.full(m, -1, dtype=np.int64)
    if n == 0:
        return out
    rows, cols = np.nonzero(d2 < threshold)
    taken = np.zeros(n, dtype=bool)
    for k in np.argsort(d2[rows, cols], kind="stable"):
        i, j = rows[k], cols[k]
        if out[i] < 0 and not taken[j]:
            out[i], taken[j] = j, True
    return out


def joint_compatibility(compatible: np.ndarray, joint_d2: Callable[[Pairs], float],
                        probability: float, dof: int = 2) -> np.ndarray:
    """JCBB (Neira & Tardós 2001, section IV): the largest jointly compatible hypothesis.

    Parameters
    ----------
    compatible : ndarray of bool, shape (M, L)
        Individually compatible pairs (inside the χ² gate); only these are tried.
    joint_d2 : callable
        ``joint_d2(pairs)`` is the squared Mahalanobis distance of the stacked innovation of
        ``pairs`` under its joint covariance (correlated through the state).
    probability : float
        Gate probability of the joint test; the threshold grows with the hypothesis size.
    dof : int
        Dimensions per pairing.

    Returns
    -------
    ndarray of int, shape (M,)
    """
    m = compatible.shape[0]
    thresholds = [gate(probability, dof * k) if k else 0.0 for k in range(m + 1)]
    best: dict[str, object] = {"pairs": [], "d2": np.inf}

    def search(i: int, pairs: list[tuple[int, int]], d2: float) -> None:
        if i == m:
            if len(pairs) > len(best["pairs"]) or (
                    len(pairs) == len(best["pairs"]) and d2 < best["d2"]):
                best["pairs"], best["d2"] = list(pairs), d2
            return
        used = {j for _, j in pairs}
        for j in np.flatnonzero(compatible[i]):
            if j in used:
                continue
            trial = pairs + [(i, int(j))]
            trial_d2 = joint_d2(trial)
            if trial_d2 < thresholds[len(trial)]:
                search(i + 1, trial, trial_d2)
        if len(pairs) + (m - i - 1) > len(best["pairs"]):  # the paper's bound: can still win
            search(i + 1, pairs, d2)

    search(0, [], 0.0)
    out = np.full(m, -1, dtype=np.int64)
    for i, j in best["pairs"]:
        out[i] = j
    return out
