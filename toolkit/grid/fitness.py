"""Duckett's map-quality fitness of candidate trajectories (duckett-genetic-algorithm-slam.md,
section IV.B).

For the count grid of a trajectory (:mod:`toolkit.grid.counts`):

* ``MC1 = Σ_i min(occ_i, emp_i)`` — map consistency;
* ``MC2 = (c_max − c_min + 1)(r_max − r_min + 1)`` — map compactness, the area in cells of the
  bounding box of the cells with ``occ_i > 0``. The box is *inclusive*: it covers whole cells,
  so a single occupied cell has area 1 and a map without one has area 0 (the paper's
  ``(x_max − x_min)(y_max − y_min)`` measured between the box's edges);
* ``F = MC1 + w MC2``, ``w = 0.3``; lower is better;
* ``n_occupied`` — the number of cells with ``occ_i > 0``, an orientation-free compactness.

:class:`FitnessEvaluator` is the fast path for a GA: parallel over candidates, with caching
that never changes a result (:mod:`toolkit.grid.cache`). The plain path is
:func:`plain_fitness` (the reference kernel plus numpy), which it matches exactly.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from toolkit.grid.beams import Beams
from toolkit.grid.counts import CountGrid, plain_count_grid
from toolkit.grid.spec import GridSpec

DUCKETT_WEIGHT = 0.3


@dataclass(eq=False)
class FitnessResult:
    """Fitness of P candidate trajectories; every field has shape (P,).

    Attributes
    ----------
    f : ndarray of float64
        ``MC1 + w MC2``.
    mc1 : ndarray of int64
    mc2 : ndarray of int64
        Inclusive bounding-box area in cells (module docstring).
    n_occupied : ndarray of int64
    """

    f: np.ndarray
    mc1: np.ndarray
    mc2: np.ndarray
    n_occupied: np.ndarray

    def __len__(self) -> int:
        return len(self.f)

    @classmethod
    def from_counts(cls, rows: np.ndarray, weight: float) -> "FitnessResult":
        """From an int64 array (P, 3) of ``(MC1, MC2, n_occupied)``."""
        rows = np.asarray(rows, dtype=np.int64).reshape(-1, 3)
        mc1, mc2, n_occ = (rows[:, i].copy() for i in range(3))
        return cls(mc1 + float(weight) * mc2, mc1, mc2, n_occ)

    @classmethod
    def concatenate(cls, parts: list["FitnessResult"]) -> "FitnessResult":
        """Results of several populations, in order."""
        return cls(*(np.concatenate([getattr(p, name) for p in parts])
                     for name in ("f", "mc1", "mc2", "n_occupied")))


def grid_counts(grid: CountGrid) -> np.ndarray:
    """``(MC1, MC2, n_occupied)`` of one count grid, int64 (3,), by plain numpy."""
    occupied = grid.occupied > 0
    mc1 = int(np.minimum(grid.occupied, grid.empty).sum(dtype=np.int64))
    rows = np.flatnonzero(occupied.any(axis=1))
    cols = np.flatnonzero(occupied.any(axis=0))
    mc2 = 0 if len(rows) == 0 else (rows[-1] - rows[0] + 1) * (cols[-1] - cols[0] + 1)
    return np.array([mc1, mc2, int(occupied.sum())], dtype=np.int64)


def grid_fitness(grid: CountGrid, weight: float = DUCKETT_WEIGHT) -> FitnessResult:
    """The fitness of one count grid (a result of length 1)."""
    return FitnessResult.from_counts(grid_counts(grid)[None, :], weight)


def plain_fitness(poses: np.ndarray, beams: Beams, resolution: float = 0.1,
                  weight: float = DUCKETT_WEIGHT, spec: GridSpec | None = None) -> FitnessResult:
    """Reference fitness: :func:`~toolkit.grid.counts.plain_count_grid` per candidate, then
    :func:`grid_counts`.

    Parameters
    ----------
    poses : ndarray, shape (N, 3) or (P, N, 3)
    beams : Beams
    resolution : float
        Metres.
    weight : float
        ``w`` of ``F = MC1 + w MC2``.
    spec : GridSpec, optional
        Grid to count into (grown if needed); default: each candidate's own bounds.

    Returns
    -------
    FitnessResult
    """
    stack = _as_population(poses)
    rows = [grid_counts(plain_count_grid(p, beams, resolution, spec)) for p in stack]
    return FitnessResult.from_counts(np.array(rows).reshape(-1, 3), weight)


def duckett_fitness(poses: np.ndarray, beams: Beams, resolution: float = 0.1,
                    weight: float = DUCKETT_WEIGHT) -> FitnessResult:
    """Fitness ``F = MC1 + w MC2`` of one trajectory (N, 3) or a population (P, N, 3).

    A convenience wrapper around a fresh, cache-less :class:`FitnessEvaluator`; a result of
    length 1 for a single trajectory.
    """
    from toolkit.grid.evaluator import FitnessEvaluator

    return FitnessEvaluator(beams, resolution, weight, cache_bytes=0).evaluate(poses)


def _as_population(poses: np.ndarray) -> np.ndarray:
    arr = np.asarray(poses, dtype=np.float64)
    if arr.ndim == 2:
        arr = arr[None]
    if arr.ndim != 3 or arr.shape[2] != 3:
        raise ValueError(f"need poses of shape (N, 3) or (P, N, 3), got {arr.shape}")
    return np.ascontiguousarray(arr)
