"""Occupancy grids: the numba kernel set every grid-based part of slamkit shares.

* :class:`GridSpec` — resolution, origin and shape on one world lattice per resolution.
* :func:`prepare_beams` → :class:`Beams` — subsampled, cut beam end points in the robot frame.
* :func:`count_grid` / :func:`plain_count_grid` → :class:`CountGrid` — occupied and empty
  counts per cell (fast kernel / plain reference kernel; identical results).
* :func:`log_odds_grid`, :func:`integrate_scan` → :class:`LogOddsGrid`.
* :class:`FitnessEvaluator`, :func:`duckett_fitness`, :func:`plain_fitness` →
  :class:`FitnessResult` — Duckett's ``F = MC1 + w MC2`` (duckett-genetic-algorithm-slam.md,
  section IV.B) over populations of trajectories.
* :func:`write_map` (PGM + YAML for ROS map_server), :func:`write_png`,
  :func:`occupancy_probability`.

The line model and the cell conventions are documented in :mod:`toolkit.grid.raycast` and
:mod:`toolkit.grid.spec`.
"""

from toolkit.grid.beams import Beams, prepare_beams
from toolkit.grid.counts import CountGrid, count_grid, plain_count_grid
from toolkit.grid.evaluator import FitnessEvaluator
from toolkit.grid.export import map_image, occupancy_probability, read_pgm, write_map, write_png
from toolkit.grid.fitness import (
    FitnessResult, duckett_fitness, grid_counts, grid_fitness, plain_fitness,
)
from toolkit.grid.logodds import LogOddsGrid, integrate_scan, log_odds_grid
from toolkit.grid.spec import GridSpec

__all__ = [
    "Beams",
    "CountGrid",
    "FitnessEvaluator",
    "FitnessResult",
    "GridSpec",
    "LogOddsGrid",
    "count_grid",
    "duckett_fitness",
    "grid_counts",
    "grid_fitness",
    "integrate_scan",
    "log_odds_grid",
    "map_image",
    "occupancy_probability",
    "plain_count_grid",
    "plain_fitness",
    "prepare_beams",
    "read_pgm",
    "write_map",
    "write_png",
]
