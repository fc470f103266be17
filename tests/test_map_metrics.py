"""Map metrics on hand-made grids, and end to end on a simulated log."""

import numpy as np
import pytest

from evaluation.map_metrics import (
    compactness, consistency, map_metrics, map_quality, occupied_agreement,
    path_conflicts,
)
from toolkit.config.experiment import MapMetric
from toolkit.grid import CountGrid, GridSpec
from toolkit.sim import simulate
from toolkit.types import Trajectory


def _grid(occupied, empty, resolution=1.0, origin=(0.0, 0.0)):
    occupied, empty = np.asarray(occupied, np.int32), np.asarray(empty, np.int32)
    return CountGrid(GridSpec(resolution, origin, occupied.shape), occupied, empty)


def test_consistency_and_compactness_by_definition():
    occ = [[0, 2, 0, 0], [0, 0, 0, 1], [0, 0, 0, 0]]
    emp = [[5, 1, 0, 3], [0, 0, 0, 4], [1, 0, 0, 0]]
    grid = _grid(occ, emp)
    assert consistency(grid) == 1 + 1  # min(2,1) + min(1,4)
    assert compactness(grid) == 2 * 3  # rows 0..1, cols 1..3, inclusive
    quality = map_quality(grid, Trajectory(np.zeros(1), np.zeros((1, 3))), weight=0.3)
    assert quality["map_f"] == pytest.approx(2 + 0.3 * 6)
    assert quality["map_occupied_cells"] == 2
    assert quality["map_obs_per_occupied"] == pytest.approx(1.5)


def test_empty_map_has_zero_compactness():
    assert compactness(_grid(np.zeros((3, 3)), np.ones((3, 3)))) == 0


def test_path_conflicts_count_positions_in_occupied_cells():
    grid = _grid([[0, 1], [0, 0]], np.zeros((2, 2)))
    path = Trajectory(np.zeros(4), [[0.5, 0.5, 0], [1.5, 0.5, 0], [1.2, 0.7, 0], [9.0, 9.0, 0]])
    assert path_conflicts(grid, path) == 2  # two points in cell (0, 1); one outside the grid


def test_agreement_within_one_cell():
    ref = np.zeros((5, 5), np.int32)
    ref[2, 2] = 3
    est = np.zeros((5, 5), np.int32)
    est[2, 3] = 3  # one cell off: still agrees
    est[0, 0] = 3  # far off: a false positive
    result = occupied_agreement(_grid(est, np.zeros((5, 5))), _grid(ref, np.zeros((5, 5))))
    assert result["map_precision"] == pytest.approx(0.5)
    assert result["map_recall"] == pytest.approx(1.0)
    assert result["map_f1"] == pytest.approx(2 / 3)


def test_reference_map_beats_dead_reckoning_on_a_simulated_loop():
    log = simulate("office-loop", seed=2)
    settings = MapMetric()
    truth = map_metrics(log, log.reference, settings, aligned=log.reference)
    odometry = log.dead_reckoning()
    from evaluation.align import align_trajectory

    drift = map_metrics(log, odometry, settings, aligned=align_trajectory(log.reference, odometry))
    assert truth["map_mc1"] < drift["map_mc1"]
    assert truth["map_f1"] > 0.95 and drift["map_f1"] < truth["map_f1"] - 0.1
    assert truth["map_path_conflicts"] <= drift["map_path_conflicts"]
