"""Map-quality metrics of an estimated trajectory, from the map its scans build.

* Duckett's map consistency ``MC1 = Σ_i min(occ_i, emp_i)``, compactness ``MC2`` (bounding-box
  area of the cells with ``occ > 0``, in cells) and fitness ``F = MC1 + w·MC2``
  (duckett-genetic-algorithm-slam.md, section IV.B). Lower is better.
* Omranpour & Shiry's measures (omranpour-pso-ga-reduced-search-space.txt): the number of
  occupied cells (Eq. 1 without its sign), the mean number of observations per occupied cell
  (Eq. 2 / Eq. 6), and the path points that conflict with mapped obstacles (Eq. 7, first term).
* Agreement with the reference map: both maps are built from the same scans, the estimate's
  after least-squares SE(2) alignment of its trajectory to the reference, on one grid; occupied
  cells (``occ > emp``) are compared within one cell (a 3×3 neighbourhood).

Every map is rebuilt from a trajectory and the log's scans, whatever map a backend returns,
so all backends are scored the same way.
"""

from __future__ import annotations

import numpy as np
from scipy import ndimage

from toolkit.config.experiment import MapMetric
from toolkit.grid import CountGrid, GridSpec, count_grid, prepare_beams
from toolkit.types import Log, Trajectory


def consistency(grid: CountGrid) -> float:
    """Duckett's MC1: ``Σ_i min(occ_i, emp_i)`` over all cells."""
    return float(np.minimum(grid.occupied, grid.empty).sum())


def compactness(grid: CountGrid) -> float:
    """Duckett's MC2: ``(x_max − x_min)·(y_max − y_min)`` of the cells with ``occ > 0``, in cells.

    Extents are counted inclusively (a single occupied cell has area 1), as in
    :mod:`toolkit.grid`'s fitness kernels.
    """
    rows, cols = np.nonzero(grid.occupied > 0)
    if len(rows) == 0:
        return 0.0
    return float((rows.max() - rows.min() + 1) * (cols.max() - cols.min() + 1))


def path_conflicts(grid: CountGrid, trajectory: Trajectory) -> int:
    """Omranpour Eq. 7, first term: trajectory positions that fall in cells with ``occ > 0``."""
    rows, cols = grid.spec.cell_of(trajectory.xy)
    h, w = grid.occupied.shape
    inside = (rows >= 0) & (rows < h) & (cols >= 0) & (cols < w)
    return int((grid.occupied[rows[inside], cols[inside]] > 0).sum())


def map_quality(grid: CountGrid, trajectory: Trajectory, weight: float) -> dict[str, float]:
    """Duckett's and Omranpour's measures of one count grid."""
    occupied = grid.occupied > 0
    n_occupied = int(occupied.sum())
    mc1, mc2 = consistency(grid), compactness(grid)
    return {
        "map_mc1": mc1,
        "map_mc2": mc2,
        "map_f": mc1 + weight * mc2,
        "map_occupied_cells": float(n_occupied),
        "map_obs_per_occupied": float(grid.occupied[occupied].sum() / n_occupied) if n_occupied else 0.0,
        "map_path_conflicts": float(path_conflicts(grid, trajectory)),
    }


def occupied_agreement(estimate: CountGrid, reference: CountGrid) -> dict[str, float]:
    """Precision, recall and F1 of occupied cells (``occ > emp``) within one cell.

    Both grids must share one :class:`GridSpec`.
    """
    est = estimate.occupied > estimate.empty
    ref = reference.occupied > reference.empty
    near = np.ones((3, 3), dtype=bool)
    precision = float((est & ndimage.binary_dilation(ref, near)).sum() / max(est.sum(), 1))
    recall = float((ref & ndimage.binary_dilation(est, near)).sum() / max(ref.sum(), 1))
    f1 = 2 * precision * recall / (precision + recall) if precision + recall > 0 else 0.0
    return {"map_precision": precision, "map_recall": recall, "map_f1": f1}


def map_metrics(
    log: Log, estimate: Trajectory, settings: MapMetric, aligned: Trajectory | None = None
) -> dict[str, float]:
    """All map metrics of ``estimate`` on ``log`` (which must have scans).

    Parameters
    ----------
    log : Log
        Supplies the scans and, if present, the reference trajectory.
    estimate : Trajectory
        One pose per log step.
    settings : MapMetric
        Grid resolution, beam subsampling, range cut and the weight w of F.
    aligned : Trajectory, optional
        ``estimate`` aligned to the reference (as ATE aligns it); needed for the agreement
        metrics, which are skipped without it or without a reference.

    Returns
    -------
    dict of str to float
        ``map_mc1, map_mc2, map_f, map_occupied_cells, map_obs_per_occupied,
        map_path_conflicts`` and, with a reference, ``map_precision, map_recall, map_f1``.
    """
    beams = prepare_beams(log.scans, beam_step=settings.beam_step, range_cut=settings.range_cut)
    grid = count_grid(estimate.poses, beams, resolution=settings.resolution)
    out = map_quality(grid, estimate, settings.weight)
    if log.reference is not None and aligned is not None:
        spec = _common_spec(aligned, log.reference, beams, settings.resolution)
        est = count_grid(aligned.poses, beams, resolution=settings.resolution, spec=spec)
        ref = count_grid(log.reference.poses, beams, resolution=settings.resolution, spec=spec)
        out.update(occupied_agreement(est, ref))
    return out


def _common_spec(a: Trajectory, b: Trajectory, beams, resolution: float) -> GridSpec:
    """A grid covering both trajectories and every beam end point seen from either."""
    reach = float(np.linalg.norm(beams.local, axis=-1).max()) if beams.local.size else 0.0
    corners = []
    for traj in (a, b):
        corners += [traj.xy.min(axis=0) - reach, traj.xy.max(axis=0) + reach]
    return GridSpec.covering(np.array(corners), resolution)
