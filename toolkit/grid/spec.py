"""Grid geometry: :class:`GridSpec`, a window onto one fixed world lattice per resolution.

Every grid of a given resolution is a window onto the same lattice: world point ``(x, y)``
lies in lattice cell ``(floor(y * (1 / resolution)), floor(x * (1 / resolution)))`` (rows are
y, columns are x). A spec's origin is the lower-left corner of its cell ``(0, 0)`` and must be
a lattice corner, so that grids built over different bounds (one per candidate trajectory,
per particle, or grown while mapping) agree cell for cell and their counts never depend on
where the bounds happened to fall. The multiplication by ``1 / resolution`` (not a
division) is what the numba kernels in :mod:`toolkit.grid.raycast` compute too.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

#: How far (in cells) an origin may sit from a lattice corner and still be accepted.
LATTICE_TOLERANCE = 1e-6


def lattice_index(values: np.ndarray, resolution: float) -> np.ndarray:
    """Lattice indices ``floor(v * (1 / resolution))`` of world coordinates, int64."""
    return np.floor(np.asarray(values, dtype=float) * (1.0 / resolution)).astype(np.int64)


@dataclass(frozen=True)
class GridSpec:
    """Resolution, placement and size of a 2D grid.

    Attributes
    ----------
    resolution : float
        Cell side, metres.
    origin : tuple of float
        ``(x, y)`` of the lower-left corner of cell ``(0, 0)``, metres; a multiple of
        ``resolution`` (a corner of the world lattice, see the module docstring).
    shape : tuple of int
        ``(height, width)``: rows are y (row 0 at the lowest y), columns are x.
    """

    resolution: float
    origin: tuple[float, float]
    shape: tuple[int, int]

    def __post_init__(self) -> None:
        res = float(self.resolution)
        if not res > 0.0 or not np.isfinite(res):
            raise ValueError(f"grid resolution must be positive, got {self.resolution}")
        ox, oy = (float(v) for v in self.origin)
        for name, value in (("x", ox), ("y", oy)):
            cells = value * (1.0 / res)
            if not np.isfinite(cells) or abs(cells - round(cells)) > LATTICE_TOLERANCE:
                raise ValueError(
                    f"grid origin {name}={value} is not a multiple of the resolution {res}; "
                    "use GridSpec.covering() or an origin on the cell lattice")
        height, width = (int(v) for v in self.shape)
        if height < 0 or width < 0:
            raise ValueError(f"grid shape must be non-negative, got {self.shape}")
        object.__setattr__(self, "resolution", res)
        object.__setattr__(self, "origin", (ox, oy))
        object.__setattr__(self, "shape", (height, width))

    @property
    def offset(self) -> tuple[int, int]:
        """Lattice index ``(row, col)`` of cell ``(0, 0)``."""
        inv = 1.0 / self.resolution
        return int(round(self.origin[1] * inv)), int(round(self.origin[0] * inv))

    @property
    def extent(self) -> tuple[float, float, float, float]:
        """``(x_min, x_max, y_min, y_max)`` of the grid's area, metres."""
        height, width = self.shape
        x0, y0 = self.origin
        return x0, x0 + width * self.resolution, y0, y0 + height * self.resolution

    @classmethod
    def from_cells(cls, resolution: float, row_min: int, col_min: int, row_max: int,
                   col_max: int) -> "GridSpec":
        """The spec whose cells are lattice rows ``row_min..row_max`` and columns
        ``col_min..col_max`` (inclusive)."""
        shape = (max(int(row_max) - int(row_min) + 1, 0), max(int(col_max) - int(col_min) + 1, 0))
        return cls(resolution, (int(col_min) * resolution, int(row_min) * resolution), shape)

    @classmethod
    def covering(cls, points: np.ndarray, resolution: float, margin_cells: int = 2) -> "GridSpec":
        """The smallest lattice-aligned grid holding ``points`` plus a margin.

        Parameters
        ----------
        points : ndarray, shape (M, 2)
            ``(x, y)`` world points, metres; at least one.
        resolution : float
            Cell side, metres.
        margin_cells : int
            Empty cells added on every side.

        Returns
        -------
        GridSpec
        """
        pts = np.asarray(points, dtype=float).reshape(-1, 2)
        if len(pts) == 0:
            raise ValueError("GridSpec.covering needs at least one point")
        cols = lattice_index(pts[:, 0], resolution)
        rows = lattice_index(pts[:, 1], resolution)
        m = int(margin_cells)
        return cls.from_cells(resolution, rows.min() - m, cols.min() - m, rows.max() + m,
                              cols.max() + m)

    def cell_of(self, xy: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Grid ``(rows, cols)`` of world points, int64 arrays of shape (M,).

        Points outside the grid give indices outside ``[0, height)`` / ``[0, width)``; they
        are not clipped.
        """
        pts = np.asarray(xy, dtype=float).reshape(-1, 2)
        row0, col0 = self.offset
        return (lattice_index(pts[:, 1], self.resolution) - row0,
                lattice_index(pts[:, 0], self.resolution) - col0)

    def union(self, other: "GridSpec") -> "GridSpec":
        """The smallest grid holding both ``self`` and ``other`` (same resolution)."""
        if not np.isclose(self.resolution, other.resolution, rtol=1e-12, atol=0.0):
            raise ValueError(
                f"cannot unite grids of resolution {self.resolution} and {other.resolution}")
        boxes = [s._cell_box() for s in (self, other) if s.shape[0] > 0 and s.shape[1] > 0]
        if not boxes:
            return self
        return GridSpec.from_cells(self.resolution, min(b[0] for b in boxes),
                                   min(b[1] for b in boxes), max(b[2] for b in boxes),
                                   max(b[3] for b in boxes))

    def covers(self, other: "GridSpec") -> bool:
        """Whether every cell of ``other`` is a cell of ``self``."""
        a, b = self._cell_box(), other._cell_box()
        return a[0] <= b[0] and a[1] <= b[1] and a[2] >= b[2] and a[3] >= b[3]

    def _cell_box(self) -> tuple[int, int, int, int]:
        """Lattice ``(row_min, col_min, row_max, col_max)``, inclusive."""
        row0, col0 = self.offset
        return row0, col0, row0 + self.shape[0] - 1, col0 + self.shape[1] - 1
