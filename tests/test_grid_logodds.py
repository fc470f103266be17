"""Log-odds grids: update values, clamping, and integrate_scan growing the grid."""

import numpy as np
import pytest

from toolkit.grid import (
    Beams, GridSpec, LogOddsGrid, count_grid, integrate_scan, log_odds_grid,
)


def _one_beam(n_scans, end=(3.0, 0.0), hit=True):
    local = np.tile(np.array(end, float), (n_scans, 1, 1))
    return Beams(local, np.full((n_scans, 1), hit))


def test_one_hit_adds_l_occ_at_the_end_and_l_free_on_the_way():
    grid = log_odds_grid(np.array([[0.5, 0.5, 0.0]]), _one_beam(1), resolution=1.0)
    (r,), (c,) = grid.spec.cell_of(np.array([[0.5, 0.5]]))
    row = grid.log_odds[r, c:c + 4]
    assert row == pytest.approx([-0.4, -0.4, -0.4, 0.85])
    assert np.count_nonzero(grid.log_odds) == 4


def test_clamping_after_every_update():
    poses = np.tile([0.5, 0.5, 0.0], (40, 1))
    grid = log_odds_grid(poses, _one_beam(40), resolution=1.0, l_min=-2.0, l_max=3.0)
    (r,), (c,) = grid.spec.cell_of(np.array([[0.5, 0.5]]))
    assert grid.log_odds[r, c] == pytest.approx(-2.0)
    assert grid.log_odds[r, c + 3] == pytest.approx(3.0)
    # clamped per update, not at the end: one free pass after saturation leaves 3 - 0.4
    free = Beams(np.array([[[4.0, 0.0]]]), np.array([[False]]))
    integrate_scan(grid, np.array([0.5, 0.5, 0.0]), free.local[0], free.hit[0])
    assert grid.log_odds[r, c + 3] == pytest.approx(2.6)


def test_unknown_cells_stay_zero_and_occupancy_follows_counts():
    rng = np.random.default_rng(0)
    poses = np.column_stack([rng.uniform(-2, 2, (30, 2)), rng.uniform(-3, 3, 30)])
    local = rng.uniform(-5, 5, (30, 12, 2))
    beams = Beams(local, rng.random((30, 12)) < 0.7)
    lo = log_odds_grid(poses, beams, resolution=0.2)
    counts = count_grid(poses, beams, resolution=0.2)
    assert lo.spec == counts.spec
    touched = (counts.occupied + counts.empty) > 0
    assert np.array_equal(lo.log_odds != 0, touched)


def test_integrate_scan_grows_and_keeps_earlier_values():
    rng = np.random.default_rng(1)
    poses = np.column_stack([np.linspace(-3, 40, 25), np.linspace(2, -30, 25),
                             rng.uniform(-3, 3, 25)])
    beams = Beams(rng.uniform(-6, 6, (25, 9, 2)), rng.random((25, 9)) < 0.6)
    grid = LogOddsGrid.zeros(GridSpec(0.1, (-1.0, -1.0), (10, 10)))
    shapes = []
    for k in range(25):
        integrate_scan(grid, poses[k], beams.local[k], beams.hit[k])
        shapes.append(grid.spec.shape)
    batch = log_odds_grid(poses, beams, resolution=0.1)
    assert grid.spec.covers(batch.spec) and len(set(shapes)) > 1
    dr = batch.spec.offset[0] - grid.spec.offset[0]
    dc = batch.spec.offset[1] - grid.spec.offset[1]
    h, w = batch.spec.shape
    assert np.array_equal(grid.log_odds[dr:dr + h, dc:dc + w], batch.log_odds)
    assert np.count_nonzero(grid.log_odds) == np.count_nonzero(batch.log_odds)
