"""Time-stamp association of two trajectories, as evo's ``sync.associate_trajectories``.

For ``slamkit evaluate REF EST`` on TUM files sampled at different times: poses are paired by
nearest time stamp within ``max_diff`` seconds (Sturm et al. 2012, ``associate.py``; Grupp,
evo, ``core/sync.py``, ``SyncMethod.nearest_time``). evo's rules are kept exactly:

* the shorter trajectory drives the search (the estimate when both have equal length), so
  none of its poses is paired twice; a pose of the longer one may be used more than once;
* ``offset`` is added to the estimate's stamps for matching only; both returned trajectories
  keep their own stamps;
* on sorted stamps, a stamp outside ``[first - max_diff, last + max_diff]`` of the other is
  skipped, otherwise the upper neighbour wins if strictly closer, else the lower one, each
  only within ``max_diff``; unsorted stamps fall back to the plain nearest stamp.
"""

from __future__ import annotations

import logging

import numpy as np

from evaluation.align import EvaluationError
from toolkit.types import Trajectory

logger = logging.getLogger(__name__)

_CHUNK = 4096


def _match_sorted(
    stamps_1: np.ndarray, stamps_2: np.ndarray, max_diff: float
) -> tuple[np.ndarray, np.ndarray]:
    """evo's binary-search matching on sorted ``stamps_2`` (``matching_time_indices``)."""
    inside = (stamps_1 >= stamps_2[0] - max_diff) & (stamps_1 <= stamps_2[-1] + max_diff)
    upper = np.minimum(np.searchsorted(stamps_2, stamps_1, side="right"), len(stamps_2) - 1)
    diff_ub = stamps_2[upper] - stamps_1
    diff_lb = np.where(upper > 0, stamps_1 - stamps_2[np.maximum(upper - 1, 0)], np.inf)
    take_ub = (diff_ub <= max_diff) & (diff_ub < diff_lb)
    take_lb = ~take_ub & (diff_lb <= max_diff) & (diff_lb <= diff_ub)
    keep = inside & (take_ub | take_lb)
    best = np.where(take_ub, upper, upper - 1)
    return np.nonzero(keep)[0], best[keep]


def _match_unsorted(
    stamps_1: np.ndarray, stamps_2: np.ndarray, max_diff: float
) -> tuple[np.ndarray, np.ndarray]:
    """evo's linear fallback: nearest stamp (first on ties) within ``max_diff``."""
    best = np.empty(len(stamps_1), dtype=int)
    gap = np.empty(len(stamps_1))
    for lo in range(0, len(stamps_1), _CHUNK):
        diffs = np.abs(stamps_2[None, :] - stamps_1[lo : lo + _CHUNK, None])
        best[lo : lo + _CHUNK] = np.argmin(diffs, axis=1)
        gap[lo : lo + _CHUNK] = diffs[np.arange(len(diffs)), best[lo : lo + _CHUNK]]
    keep = gap <= max_diff
    return np.nonzero(keep)[0], best[keep]


def matching_indices(
    stamps_1: np.ndarray, stamps_2: np.ndarray, max_diff: float = 0.01, offset_2: float = 0.0
) -> tuple[np.ndarray, np.ndarray]:
    """Indices of best-matching stamps, as evo's ``sync.matching_time_indices``.

    Parameters
    ----------
    stamps_1 : ndarray, shape (N,)
        Stamps to find partners for, seconds.
    stamps_2 : ndarray, shape (M,)
        Candidate partner stamps, seconds.
    max_diff : float
        Largest accepted absolute time difference, seconds.
    offset_2 : float
        Added to ``stamps_2`` before matching, seconds.

    Returns
    -------
    idx_1, idx_2 : ndarray of int, shape (K,)
        ``stamps_1[idx_1[k]]`` pairs with ``stamps_2[idx_2[k]]``; ``idx_1`` is increasing.
    """
    stamps_1 = np.asarray(stamps_1, dtype=float)
    stamps_2 = np.asarray(stamps_2, dtype=float) + offset_2
    if len(stamps_1) == 0 or len(stamps_2) == 0:
        return np.zeros(0, dtype=int), np.zeros(0, dtype=int)
    if np.all(np.diff(stamps_2) >= 0):
        return _match_sorted(stamps_1, stamps_2, max_diff)
    logger.warning("time stamps are not sorted; using slower linear matching")
    return _match_unsorted(stamps_1, stamps_2, max_diff)


def associate(
    reference: Trajectory, estimate: Trajectory, max_diff: float = 0.01, offset: float = 0.0
) -> tuple[Trajectory, Trajectory]:
    """Reduce two trajectories to their poses at matching time stamps.

    Parameters
    ----------
    reference, estimate : Trajectory
        Any lengths.
    max_diff : float
        Largest accepted time difference, seconds (evo's ``--t_max_diff``, default 0.01).
    offset : float
        Time offset added to the estimate's stamps for matching, seconds (evo's
        ``--t_offset``).

    Returns
    -------
    reference, estimate : Trajectory
        New trajectories of equal length, index-matched, each with its own stamps.

    Raises
    ------
    EvaluationError
        If no stamps match.
    """
    est_longer = len(estimate) > len(reference)
    short, long_ = (reference, estimate) if est_longer else (estimate, reference)
    idx_short, idx_long = matching_indices(
        short.stamps, long_.stamps, max_diff, offset if est_longer else -offset
    )
    if len(idx_short) == 0:
        raise EvaluationError(
            f"no matching time stamps between reference and estimate with max. time diff "
            f"{max_diff} s and time offset {offset} s"
        )
    logger.debug("associated %d of at most %d poses", len(idx_short), len(short))
    short_out = Trajectory(short.stamps[idx_short], short.poses[idx_short])
    long_out = Trajectory(long_.stamps[idx_long], long_.poses[idx_long])
    return (short_out, long_out) if est_longer else (long_out, short_out)
