"""Mean map entropy: how crisp the map of a trajectory is, with no reference needed.

Droeschel, Stückler & Behnke, "Local multi-resolution representation for 6D motion estimation
and mapping with a continuously rotating 3D laser scanner", ICRA 2014; used as a
reference-free registration measure by Razlaw, Droeschel, Holz & Behnke, "Evaluation of
registration methods for sparse 3D laser scans", ECMR 2015. Every hit of every scan is put
into the world at its scan's pose; each point gets the differential entropy
``h = ½ ln det(2πe Σ)`` of the points round it, and the map's figure is the mean over the
points. Lower is crisper: a wall seen twice from poses a few centimetres apart is thicker,
and its entropy higher.

In 2D, with a lattice instead of a radius search: the neighbourhood of a point is the disc of
cells whose centres lie within ``k + ½`` cells of its own cell's centre, and the points of one
cell share it. A square block instead made a rectilinear world turned by 45° read 0.23 higher,
more than 5 mm of pose noise does (0.16); the disc leaves 0.05 (the simulated office loop,
``k = 2``).
Only occupied cells are kept (sorted, looked up by offset). Per-cell sums of the points'
offsets from their cell's centre are shifted and added, so every sum stays within a few cells
of its own origin and the covariance loses no digits however far the map reaches.

It measures local consistency only. A map that is bent over tens of metres, but agrees with
itself wherever it is seen twice, is as crisp as the true one; trajectory error against a
reference (``evaluation.ate``) sees that, this does not.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from toolkit import se2
from toolkit.types import Scans

#: Cell side of the neighbourhood lattice, m.
CELL = 0.05
#: Radius of a neighbourhood in cells, less ½ (2: cell centres within 0.125 m).
HALF_WIDTH = 2
#: Neighbourhoods with fewer points than this are left out (their covariance is noise).
MIN_NEIGHBOURS = 10
#: Standard deviation added in quadrature in x and y, so that points on an exact line keep a
#: finite entropy, m.
FLOOR = 1e-3


@dataclass(frozen=True)
class MapEntropy:
    """Mean map entropy of a point map.

    Attributes
    ----------
    mean : float
        Mean over the points whose neighbourhood has at least ``min_neighbours`` points of
        ``½ ln det(2πe Σ)``, nats (Σ in m²).
    points : int
        Points that count.
    cells : int
        Occupied cells that count.
    """

    mean: float
    points: int
    cells: int


def map_points(scans: Scans, poses: np.ndarray, max_range: float = 8.0) -> np.ndarray:
    """Every hit of every scan within ``max_range`` of the robot, in the world frame.

    Parameters
    ----------
    scans : Scans
        One scan per pose.
    poses : ndarray, shape (N, 3)
        Robot pose of each scan, metres and radians.
    max_range : float
        Metres: far hits are spread by the beam's angular step, and would blur any map alike.

    Returns
    -------
    ndarray, shape (P, 2)
        Metres.
    """
    poses = np.asarray(poses, dtype=float)
    if len(poses) != len(scans.ranges):
        raise ValueError(f"{len(poses)} poses for {len(scans.ranges)} scans")
    ranges = scans.ranges
    hit = (ranges < scans.max_range) & (ranges <= max_range) & np.isfinite(ranges)
    local_x = ranges * np.cos(scans.angles)[None, :]
    local_y = ranges * np.sin(scans.angles)[None, :]
    c, s = np.cos(poses[:, 2])[:, None], np.sin(poses[:, 2])[:, None]
    x = poses[:, 0][:, None] + c * local_x - s * local_y
    y = poses[:, 1][:, None] + s * local_x + c * local_y
    return np.column_stack([x[hit], y[hit]])


def mean_map_entropy(points: np.ndarray, cell: float = CELL, half_width: int = HALF_WIDTH,
                     min_neighbours: int = MIN_NEIGHBOURS, floor: float = FLOOR) -> MapEntropy:
    """Mean of ``½ ln det(2πe Σ)`` over the points, Σ the covariance of each neighbourhood.

    Parameters
    ----------
    points : ndarray, shape (P, 2)
        The map, metres (:func:`map_points`).
    cell : float
        Lattice cell side, metres.
    half_width : int
        ``k``: a neighbourhood is the cells whose centres lie within ``k + ½`` cells of the
        point's cell's centre.
    min_neighbours : int
        Smallest neighbourhood that counts.
    floor : float
        Standard deviation added in quadrature in x and y, metres.

    Returns
    -------
    MapEntropy

    Raises
    ------
    ValueError
        If no neighbourhood has ``min_neighbours`` points.
    """
    points = np.asarray(points, dtype=float).reshape(-1, 2)
    points = points[np.all(np.isfinite(points), axis=1)]
    k = int(half_width)
    if len(points) == 0:
        raise ValueError("the map has no points")
    cells = np.floor(points / cell).astype(np.int64)
    index = cells - (cells.min(axis=0) - k)  # k free cells on the low side
    width = int(index[:, 1].max()) + k + 1  # and on the high side: no neighbour wraps a row
    occupied, inverse = np.unique(index[:, 0] * width + index[:, 1], return_inverse=True)
    inverse = inverse.reshape(-1)
    offset = points - (cells + 0.5) * cell  # within half a cell of the cell's centre
    own, u, v, uu, uv, vv = (np.bincount(inverse, w, minlength=len(occupied)) for w in (
        None, offset[:, 0], offset[:, 1], offset[:, 0] ** 2, offset[:, 0] * offset[:, 1],
        offset[:, 1] ** 2))
    own = own.astype(float)
    # Sums over the disc round each occupied cell, of the points' positions relative to its
    # centre: a point in cell c + (a, b) lies at its offset + (a, b) * cell from c's centre.
    n, sx, sy, sxx, sxy, syy = (np.zeros(len(occupied)) for _ in range(6))
    for a in range(-k, k + 1):
        for b in range(-k, k + 1):
            if a * a + b * b > (k + 0.5) ** 2:
                continue
            wanted = occupied + a * width + b
            at = np.minimum(np.searchsorted(occupied, wanted), len(occupied) - 1)
            found = occupied[at] == wanted
            into, src = np.flatnonzero(found), at[found]
            da, db = a * cell, b * cell
            m, su, sv = own[src], u[src], v[src]
            n[into] += m
            sx[into] += su + da * m
            sy[into] += sv + db * m
            sxx[into] += uu[src] + 2 * da * su + da * da * m
            sxy[into] += uv[src] + da * sv + db * su + da * db * m
            syy[into] += vv[src] + 2 * db * sv + db * db * m
    keep = n >= min_neighbours
    if not keep.any():
        raise ValueError(f"no neighbourhood of radius {k + 0.5} cells of {cell} m holds "
                         f"{min_neighbours} points")
    n, sx, sy, sxx, sxy, syy = (arr[keep] for arr in (n, sx, sy, sxx, sxy, syy))
    mx, my = sx / n, sy / n
    cxx = sxx / n - mx * mx + floor**2
    cyy = syy / n - my * my + floor**2
    cxy = sxy / n - mx * my
    entropy = 0.5 * np.log((2.0 * np.pi * np.e) ** 2 * (cxx * cyy - cxy * cxy))
    weights = own[keep]
    return MapEntropy(float(weights @ entropy / weights.sum()), int(weights.sum()),
                      int(keep.sum()))


def trajectory_map_entropy(scans: Scans, poses: np.ndarray, max_range: float = 8.0,
                           **settings: float) -> MapEntropy:
    """:func:`mean_map_entropy` of the map that ``poses`` (N, 3) make of ``scans``."""
    return mean_map_entropy(map_points(scans, poses, max_range), **settings)


def jittered(poses: np.ndarray, sigma_xy: float, sigma_theta: float,
             rng: np.random.Generator) -> np.ndarray:
    """``poses`` (N, 3) each moved by white Gaussian noise in its own frame: a calibration of
    how much pose noise a given loss of crispness amounts to."""
    noise = rng.normal(0.0, 1.0, (len(poses), 3)) * np.array([sigma_xy, sigma_xy, sigma_theta])
    return se2.compose(np.asarray(poses, dtype=float), noise)
