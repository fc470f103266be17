"""Likelihood (lookup) grids of Olson's correlative scan matcher.

Olson, "Real-time correlative scan matching", ICRA 2009: the reference points are rasterised
into a grid whose cell holds the likelihood of observing a point there,
``exp(-d^2 / (2 sigma^2))`` for ``d`` the distance to the nearest reference point, and a
pose is scored by looking its transformed query points up in that grid.

Here the field is built by stamping a precomputed Gaussian kernel (cut at
:data:`KERNEL_SIGMAS` sigma) with ``max`` at the cell of every reference point, which gives
exactly ``exp(-d^2 / (2 sigma^2))`` with ``d`` the distance between cell centres, as a
distance transform followed by the Gaussian would. Cells follow the world lattice of
:mod:`toolkit.grid.spec`: point ``(x, y)`` lies in lattice cell
``(floor(y / resolution), floor(x / resolution))``.

The multi-resolution bound (Olson, section IV) is :meth:`LikelihoodGrid.coarsened`: a grid
whose lattice cell ``(r, c)`` holds the maximum of the fine values over the ``f x f`` cells
``r .. r + f - 1``, ``c .. c + f - 1``. It is stored at the fine resolution so that the bound
holds for any guess, not only for translations aligned with coarse blocks.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numba
import numpy as np

from toolkit.grid.spec import GridSpec
from toolkit.scanmatch.result import usable_hits

#: The Gaussian kernel is cut to zero beyond this many sigma (exp(-8) = 3e-4 there).
KERNEL_SIGMAS = 4.0


@dataclass(frozen=True, eq=False)
class LikelihoodGrid:
    """A likelihood field on the world lattice, or an upper bound of one.

    Attributes
    ----------
    values : ndarray of float32, shape (H, W)
        Likelihood in ``[0, 1]`` per cell (rows are y, columns are x); read-only.
    spec : GridSpec
        Resolution (m), lattice-aligned origin and shape of ``values``.
    sigma : float
        Standard deviation of the Gaussian, metres.
    span : int
        1 for a likelihood grid; ``f`` for the bound grid of :meth:`coarsened`, whose cell
        ``(r, c)`` holds the maximum fine value over cells ``r .. r + f - 1``,
        ``c .. c + f - 1``.
    """

    values: np.ndarray
    spec: GridSpec
    sigma: float
    span: int = 1

    def __post_init__(self) -> None:
        values = np.ascontiguousarray(self.values, dtype=np.float32)
        if values.shape != self.spec.shape:
            raise ValueError(f"values {values.shape} do not match the spec {self.spec.shape}")
        values.flags.writeable = False
        object.__setattr__(self, "values", values)

    @property
    def resolution(self) -> float:
        """Cell side, metres."""
        return self.spec.resolution

    @classmethod
    def from_points(cls, points: np.ndarray, resolution: float, sigma: float) -> "LikelihoodGrid":
        """Rasterise reference points into a likelihood field.

        Parameters
        ----------
        points : ndarray, shape (N, 2)
            Reference points, metres; non-finite rows are dropped, at least one must remain.
        resolution : float
            Cell side, metres.
        sigma : float
            Standard deviation of the Gaussian, metres.

        Returns
        -------
        LikelihoodGrid
            Value 1 in the cell of every reference point, ``exp(-d^2 / (2 sigma^2))`` at
            cell-centre distance ``d`` from the nearest one, 0 beyond ``KERNEL_SIGMAS`` sigma.
        """
        pts = usable_hits(points)
        if len(pts) == 0:
            raise ValueError("a likelihood grid needs at least one finite reference point")
        kernel = gaussian_kernel(resolution, sigma)
        radius = kernel.shape[0] // 2
        spec = GridSpec.covering(pts, resolution, margin_cells=radius + 1)
        rows, cols = spec.cell_of(pts)
        values = np.zeros(spec.shape, dtype=np.float32)
        _stamp_max(values, rows, cols, kernel)
        return cls(values, spec, float(sigma))

    def coarsened(self, factor: int) -> "LikelihoodGrid":
        """The multi-resolution bound grid: the max of the fine values over every f x f block.

        Parameters
        ----------
        factor : int
            ``f``, the coarse cell side in fine cells (``ScanMatchConfig.coarse_factor``).

        Returns
        -------
        LikelihoodGrid
            ``span = factor``; for any query and any pose, its score at the pose bounds the
            fine score of every translation of that pose by ``(i, j)`` fine cells,
            ``0 <= i, j < factor``.
        """
        f = int(factor)
        if f < 1 or self.span != 1:
            raise ValueError("coarsen a fine grid (span 1) by a factor >= 1")
        row0, col0 = self.spec.offset
        height, width = self.spec.shape
        spec = GridSpec.from_cells(self.resolution, row0 - (f - 1), col0 - (f - 1),
                                   row0 + height - 1, col0 + width - 1)
        return LikelihoodGrid(_box_max(self.values, f), spec, self.sigma, f)

    def score(self, poses: np.ndarray, query: np.ndarray) -> np.ndarray:
        """Mean likelihood of the query points at each pose (Olson's lookup-table score).

        Parameters
        ----------
        poses : ndarray, shape (P, 3) or (3,)
            Query robot poses in the reference frame, metres and radians.
        query : ndarray, shape (M, 2)
            Query points in the query robot frame, metres (finite).

        Returns
        -------
        ndarray, shape (P,)
            In ``[0, 1]``; points outside the grid count 0; all zeros when ``M == 0``.
        """
        poses = np.ascontiguousarray(np.asarray(poses, dtype=float).reshape(-1, 3))
        query = np.ascontiguousarray(np.asarray(query, dtype=float).reshape(-1, 2))
        row0, col0 = self.spec.offset
        return _score_poses(self.values, 1.0 / self.resolution, row0, col0, poses, query)


def gaussian_kernel(resolution: float, sigma: float) -> np.ndarray:
    """``exp(-d^2 / (2 sigma^2))`` at cell-centre distances ``d``, cut at ``KERNEL_SIGMAS``.

    Returns
    -------
    ndarray of float32, shape (2 R + 1, 2 R + 1)
        ``R = ceil(KERNEL_SIGMAS sigma / resolution)``; the centre is 1.
    """
    radius = int(math.ceil(KERNEL_SIGMAS * sigma / resolution))
    offsets = np.arange(-radius, radius + 1) * float(resolution)
    d2 = offsets[:, None] ** 2 + offsets[None, :] ** 2
    kernel = np.exp(-d2 / (2.0 * sigma**2))
    kernel[d2 > (KERNEL_SIGMAS * sigma) ** 2] = 0.0
    return kernel.astype(np.float32)


@numba.njit(cache=True)
def _stamp_max(values, rows, cols, kernel):
    """``values = max(values, kernel centred at (rows[k], cols[k]))`` for every point k."""
    height, width = values.shape
    radius = kernel.shape[0] // 2
    for k in range(rows.shape[0]):
        for a in range(kernel.shape[0]):
            r = rows[k] + a - radius
            if r < 0 or r >= height:
                continue
            for b in range(kernel.shape[1]):
                c = cols[k] + b - radius
                if 0 <= c < width and kernel[a, b] > values[r, c]:
                    values[r, c] = kernel[a, b]


@numba.njit(cache=True)
def _box_max(values, f):
    """Out (H + f - 1, W + f - 1): ``out[r, c] = max values[r - f + 1 .. r, c - f + 1 .. c]``
    (cells outside ``values`` count 0), separable: rows first, then columns; each pass takes
    the max of ``f`` shifted copies, so the inner loops run along contiguous rows."""
    height, width = values.shape
    tmp = np.zeros((height + f - 1, width), dtype=np.float32)
    for r in range(height):
        for a in range(f):
            row = tmp[r + a]
            for c in range(width):
                row[c] = max(row[c], values[r, c])
    out = np.zeros((height + f - 1, width + f - 1), dtype=np.float32)
    for r in range(height + f - 1):
        row = out[r]
        for a in range(f):
            for c in range(width):
                row[c + a] = max(row[c + a], tmp[r, c])
    return out


@numba.njit(cache=True)
def _score_poses(values, inv_res, row0, col0, poses, query):
    """Mean of ``values`` at the cells of the query points under each pose, shape (P,).

    Same arithmetic as :func:`toolkit.se2.transform_points` then :meth:`GridSpec.cell_of`.
    """
    height, width = values.shape
    n_points = query.shape[0]
    out = np.zeros(poses.shape[0])
    if n_points == 0:
        return out
    for p in range(poses.shape[0]):
        c, s = np.cos(poses[p, 2]), np.sin(poses[p, 2])
        acc = 0.0
        for k in range(n_points):
            x = poses[p, 0] + c * query[k, 0] - s * query[k, 1]
            y = poses[p, 1] + s * query[k, 0] + c * query[k, 1]
            row = np.int64(np.floor(y * inv_res)) - row0
            col = np.int64(np.floor(x * inv_res)) - col0
            if 0 <= row < height and 0 <= col < width:
                acc += values[row, col]
        out[p] = acc / n_points
    return out
