"""Count grids: per cell, how many beams ended there (occupied) and passed through (empty).

The line model is that of :mod:`toolkit.grid.raycast` (Bresenham between the robot's cell
and the end cell; the end cell counts as occupied only for a hit). This is the "simplified
occupancy grid" of Duckett's fitness (duckett-genetic-algorithm-slam.md, section IV.B).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from toolkit.grid import raycast
from toolkit.grid.beams import Beams
from toolkit.grid.spec import GridSpec


@dataclass(eq=False)
class CountGrid:
    """Occupied and empty counts of every cell.

    Attributes
    ----------
    spec : GridSpec
    occupied : ndarray of int32, shape spec.shape
        Beams whose end cell is this cell and that are hits.
    empty : ndarray of int32, shape spec.shape
        Beams that passed through this cell, plus free-space beams ending in it.
    """

    spec: GridSpec
    occupied: np.ndarray
    empty: np.ndarray

    def __post_init__(self) -> None:
        self.occupied = np.ascontiguousarray(self.occupied, dtype=np.int32)
        self.empty = np.ascontiguousarray(self.empty, dtype=np.int32)
        if self.occupied.shape != self.spec.shape or self.empty.shape != self.spec.shape:
            raise ValueError(f"count arrays {self.occupied.shape} / {self.empty.shape} do not "
                             f"match the grid shape {self.spec.shape}")

    @classmethod
    def zeros(cls, spec: GridSpec) -> "CountGrid":
        """An all-zero grid of ``spec``."""
        return cls(spec, np.zeros(spec.shape, np.int32), np.zeros(spec.shape, np.int32))


def as_poses(poses: np.ndarray, n_scans: int) -> np.ndarray:
    """``poses`` as a C-contiguous float64 (N, 3) array with one pose per scan."""
    arr = np.ascontiguousarray(poses, dtype=np.float64)
    if arr.ndim != 2 or arr.shape != (n_scans, 3):
        raise ValueError(f"need poses of shape ({n_scans}, 3) (one per scan), got {arr.shape}")
    if not np.all(np.isfinite(arr)):
        raise ValueError("poses must be finite")
    return arr


def required_spec(poses: np.ndarray, beams: Beams, resolution: float,
                  spec: GridSpec | None = None, margin_cells: int = 2) -> GridSpec:
    """A grid holding every robot cell and beam end cell of ``poses`` and ``beams``.

    With ``spec`` given, ``spec`` itself if it already holds them all, else ``spec`` grown
    (united with the needed bounds plus ``margin_cells``). Without, the tight bounds plus
    ``margin_cells`` on every side.
    """
    if spec is not None and not np.isclose(spec.resolution, resolution, rtol=1e-12, atol=0):
        raise ValueError(f"spec resolution {spec.resolution} differs from {resolution}")
    poses = as_poses(poses, beams.n_scans)
    if len(poses) == 0:
        if spec is None:
            raise ValueError("cannot size a grid for zero scans without a spec")
        return spec
    r_lo, r_hi, c_lo, c_hi = raycast.end_cells(poses, beams.local, 1.0 / resolution)
    m = int(margin_cells)
    needed = GridSpec.from_cells(resolution, r_lo - m, c_lo - m, r_hi + m, c_hi + m)
    if spec is None:
        return needed
    tight = GridSpec.from_cells(resolution, r_lo, c_lo, r_hi, c_hi)
    return spec if spec.covers(tight) else spec.union(needed)


def count_grid(poses: np.ndarray, beams: Beams, resolution: float = 0.1,
               spec: GridSpec | None = None) -> CountGrid:
    """The count grid of a whole trajectory (fast kernel, single-threaded).

    Parameters
    ----------
    poses : ndarray, shape (N, 3)
        One robot pose per scan, world frame.
    beams : Beams
        From :func:`~toolkit.grid.beams.prepare_beams`.
    resolution : float
        Cell side, metres.
    spec : GridSpec, optional
        Grid to count into; grown if some cell falls outside. Default: the bounds of every
        pose and beam end point plus two cells.

    Returns
    -------
    CountGrid
    """
    poses = as_poses(poses, beams.n_scans)
    spec = required_spec(poses, beams, resolution, spec)
    height, width = spec.shape
    row0, col0 = spec.offset
    emp = np.zeros(height * width, np.int32)
    occ = np.zeros(height * width, np.int32)
    lx = np.ascontiguousarray(beams.local[..., 0])
    ly = np.ascontiguousarray(beams.local[..., 1])
    raycast.trace_scans(poses, lx, ly, beams.hit, 1.0 / resolution, row0, col0, width,
                        raycast.reciprocal_table(), 0, len(poses), emp, occ, raycast.empty_box())
    return CountGrid(spec, occ.reshape(height, width), emp.reshape(height, width))


def plain_count_grid(poses: np.ndarray, beams: Beams, resolution: float = 0.1,
                     spec: GridSpec | None = None) -> CountGrid:
    """The same grid as :func:`count_grid` from the plain reference kernel.

    A textbook single-threaded Bresenham with per-cell counting into two 2D arrays
    (:func:`~toolkit.grid.raycast.plain_kernel`); the benchmark's baseline and the tests'
    oracle for the fast kernels.
    """
    poses = as_poses(poses, beams.n_scans)
    spec = required_spec(poses, beams, resolution, spec)
    grid = CountGrid.zeros(spec)
    row0, col0 = spec.offset
    raycast.plain_kernel(poses, beams.local, beams.hit, 1.0 / resolution, row0, col0,
                         grid.occupied, grid.empty)
    return grid
