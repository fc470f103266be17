"""GridSpec: lattice placement, covering, cell lookup, union; and beam preparation."""

import numpy as np
import pytest

from toolkit.grid import GridSpec, prepare_beams
from toolkit.types import Scans


def test_covering_is_lattice_aligned_with_margin():
    spec = GridSpec.covering(np.array([[0.05, 0.05], [1.25, -0.35]]), 0.1, margin_cells=2)
    assert spec.offset == (-4 - 2, 0 - 2)  # rows from floor(-3.5) = -4, cols from 0
    assert spec.origin == pytest.approx((-0.2, -0.6))
    assert spec.shape == (0 - (-4) + 1 + 4, 12 - 0 + 1 + 4)


def test_cell_of_uses_floor_also_for_negative_coordinates():
    spec = GridSpec(1.0, (-3.0, -2.0), (5, 6))
    rows, cols = spec.cell_of(np.array([[-2.5, -1.5], [-0.01, 0.01], [2.99, 2.99]]))
    assert rows.tolist() == [0, 2, 4]
    assert cols.tolist() == [0, 2, 5]


def test_origin_off_the_lattice_is_refused():
    with pytest.raises(ValueError, match="multiple of the resolution"):
        GridSpec(0.1, (0.03, 0.0), (4, 4))
    with pytest.raises(ValueError):
        GridSpec(0.0, (0.0, 0.0), (4, 4))


def test_union_and_covers():
    a = GridSpec(0.5, (0.0, 0.0), (4, 4))   # lattice rows/cols 0..3
    b = GridSpec(0.5, (-1.0, 1.0), (2, 3))  # rows 2..3, cols -2..0
    u = a.union(b)
    assert u.offset == (0, -2) and u.shape == (4, 6)
    assert u.covers(a) and u.covers(b) and not a.covers(b)
    with pytest.raises(ValueError):
        a.union(GridSpec(0.25, (0.0, 0.0), (1, 1)))


def _scans():
    ranges = np.array([[1.0, 50.0, 9.0, 8.0, 0.5, 3.0],
                       [2.0, 2.0, 2.0, 2.0, 50.0, 7.99]])
    return Scans(ranges, np.linspace(-np.pi / 2, np.pi / 2, 6), max_range=50.0)


def test_beams_subsample_from_beam_zero():
    beams = prepare_beams(_scans(), beam_step=2, range_cut=8.0)
    assert beams.local.shape == (2, 3, 2)
    angles = np.linspace(-np.pi / 2, np.pi / 2, 6)[::2]
    assert np.allclose(np.arctan2(beams.local[0, :, 1], beams.local[0, :, 0]), angles)


def test_no_return_and_long_beams_are_free_space_up_to_the_cut():
    beams = prepare_beams(_scans(), beam_step=1, range_cut=8.0)
    length = np.hypot(beams.local[..., 0], beams.local[..., 1])
    assert beams.hit[0].tolist() == [True, False, False, True, True, True]
    assert beams.hit[1].tolist() == [True, True, True, True, False, True]
    assert np.allclose(length[0], [1.0, 8.0, 8.0, 8.0, 0.5, 3.0])
    assert np.allclose(length[1, 4], 8.0)
    assert not beams.local.flags.writeable and not beams.hit.flags.writeable


def test_cut_beyond_the_sensor_range_stops_at_max_range():
    beams = prepare_beams(_scans(), beam_step=1, range_cut=80.0)
    assert np.hypot(*beams.local[0, 1]) == pytest.approx(50.0)
    assert not beams.hit[0, 1]
