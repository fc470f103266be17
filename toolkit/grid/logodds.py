"""Log-odds occupancy grids: batch over a trajectory, or scan by scan for a particle filter.

Same cells as the count grids (:mod:`toolkit.grid.raycast`): every traversed cell adds
``l_free``, the end cell ``l_occ`` for a hit and ``l_free`` otherwise, and each cell is
clamped to ``[l_min, l_max]`` after every update (Moravec & Elfes's additive log-odds with
Thrun's clamping), in scan and beam order.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from toolkit.grid import raycast
from toolkit.grid.beams import Beams
from toolkit.grid.counts import as_poses, required_spec
from toolkit.grid.spec import GridSpec

#: A grid grown by :func:`integrate_scan` gains at least this many cells on the grown side.
GROWTH_CELLS = 32
_RECIP = raycast.reciprocal_table()


@dataclass(eq=False)
class LogOddsGrid:
    """A log-odds occupancy grid and its update parameters.

    Attributes
    ----------
    spec : GridSpec
    log_odds : ndarray of float32, shape spec.shape
        0 is the prior (unknown).
    l_occ, l_free : float
        Added to a hit's end cell / to every other traversed cell.
    l_min, l_max : float
        Clamping bounds.
    """

    spec: GridSpec
    log_odds: np.ndarray
    l_occ: float = 0.85
    l_free: float = -0.4
    l_min: float = -5.0
    l_max: float = 5.0

    def __post_init__(self) -> None:
        self.log_odds = np.ascontiguousarray(self.log_odds, dtype=np.float32)
        if self.log_odds.shape != self.spec.shape:
            raise ValueError(f"log-odds array {self.log_odds.shape} does not match the grid "
                             f"shape {self.spec.shape}")
        if not self.l_min <= 0.0 <= self.l_max:
            raise ValueError("need l_min <= 0 <= l_max")

    @classmethod
    def zeros(cls, spec: GridSpec, **params: float) -> "LogOddsGrid":
        """An all-unknown grid of ``spec``; ``params`` are the update parameters."""
        return cls(spec, np.zeros(spec.shape, np.float32), **params)

    def _add(self, poses: np.ndarray, local: np.ndarray, hit: np.ndarray) -> None:
        row0, col0 = self.spec.offset
        raycast.log_odds_kernel(poses, local, hit, 1.0 / self.spec.resolution, row0, col0,
                                self.spec.shape[1], _RECIP,
                                self.log_odds.reshape(-1), self.l_occ, self.l_free, self.l_min,
                                self.l_max)


def log_odds_grid(poses: np.ndarray, beams: Beams, resolution: float = 0.1, l_occ: float = 0.85,
                  l_free: float = -0.4, l_min: float = -5.0, l_max: float = 5.0,
                  spec: GridSpec | None = None) -> LogOddsGrid:
    """The log-odds grid of a whole trajectory.

    Parameters
    ----------
    poses : ndarray, shape (N, 3)
        One pose per scan.
    beams : Beams
    resolution : float
        Metres.
    l_occ, l_free, l_min, l_max : float
        Update and clamping values (see :class:`LogOddsGrid`).
    spec : GridSpec, optional
        Grown if needed; default: the bounds of all poses and end points plus two cells.

    Returns
    -------
    LogOddsGrid
    """
    poses = as_poses(poses, beams.n_scans)
    grid = LogOddsGrid.zeros(required_spec(poses, beams, resolution, spec), l_occ=l_occ,
                             l_free=l_free, l_min=l_min, l_max=l_max)
    grid._add(poses, beams.local, beams.hit)
    return grid


def integrate_scan(grid: LogOddsGrid, pose: np.ndarray, local: np.ndarray,
                   hit: np.ndarray) -> LogOddsGrid:
    """Add one scan to ``grid`` in place, growing it first if the scan leaves it.

    Parameters
    ----------
    grid : LogOddsGrid
        Updated in place; when the scan reaches outside, ``grid.spec`` and
        ``grid.log_odds`` are replaced by a larger grid (old values copied at their offset,
        at least :data:`GROWTH_CELLS` new cells on each grown side).
    pose : ndarray, shape (3,)
        Robot pose, world frame.
    local : ndarray, shape (B, 2)
        Beam end points in the robot frame (a row of :attr:`Beams.local`).
    hit : ndarray of bool, shape (B,)

    Returns
    -------
    LogOddsGrid
        ``grid`` itself.
    """
    poses = np.ascontiguousarray(pose, dtype=np.float64).reshape(1, 3)
    local = np.ascontiguousarray(local, dtype=np.float64).reshape(1, -1, 2)
    hit = np.ascontiguousarray(hit, dtype=np.bool_).reshape(1, -1)
    if hit.shape[1] != local.shape[1]:
        raise ValueError(f"{local.shape[1]} beam end points but {hit.shape[1]} hit flags")
    r_lo, r_hi, c_lo, c_hi = raycast.end_cells(poses, local, 1.0 / grid.spec.resolution)
    g_lo_r, g_lo_c, g_hi_r, g_hi_c = grid.spec._cell_box()
    if r_lo < g_lo_r or c_lo < g_lo_c or r_hi > g_hi_r or c_hi > g_hi_c:
        _grow(grid, GridSpec.from_cells(grid.spec.resolution, r_lo, c_lo, r_hi, c_hi))
    grid._add(poses, local, hit)
    return grid


def _grow(grid: LogOddsGrid, needed: GridSpec) -> None:
    """Reallocate ``grid`` to cover ``needed`` too, with a margin on the grown sides."""
    old_lo_r, old_lo_c, old_hi_r, old_hi_c = grid.spec._cell_box()
    lo_r, lo_c, hi_r, hi_c = grid.spec.union(needed)._cell_box()
    pad = max(GROWTH_CELLS, max(grid.spec.shape) // 4)
    lo_r -= pad if lo_r < old_lo_r else 0
    lo_c -= pad if lo_c < old_lo_c else 0
    hi_r += pad if hi_r > old_hi_r else 0
    hi_c += pad if hi_c > old_hi_c else 0
    spec = GridSpec.from_cells(grid.spec.resolution, lo_r, lo_c, hi_r, hi_c)
    values = np.zeros(spec.shape, np.float32)
    dr, dc = old_lo_r - lo_r, old_lo_c - lo_c
    height, width = grid.spec.shape
    values[dr:dr + height, dc:dc + width] = grid.log_odds
    grid.spec, grid.log_odds = spec, values
