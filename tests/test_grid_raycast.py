"""Ray casting into count grids: hand-made rays with known counts, and fast == plain."""

import numpy as np
import pytest

from toolkit.grid import Beams, GridSpec, count_grid, plain_count_grid

BUILDERS = {"fast": count_grid, "plain": plain_count_grid}


def _counts(builder, pose, ends, hits, resolution=1.0):
    """Counts of one scan as {(lattice row, col): (occ, emp)}."""
    beams = Beams(np.array([ends], float), np.array([hits]))
    grid = BUILDERS[builder](np.array([pose], float), beams, resolution)
    row0, col0 = grid.spec.offset
    out = {}
    for r, c in zip(*np.nonzero(grid.occupied + grid.empty)):
        out[(int(r) + row0, int(c) + col0)] = (int(grid.occupied[r, c]), int(grid.empty[r, c]))
    return out


@pytest.mark.parametrize("builder", BUILDERS)
def test_straight_ray_counts_every_cell_before_the_end_as_empty(builder):
    counts = _counts(builder, (0.5, 0.5, 0.0), [(4.0, 0.0)], [True])
    assert counts == {(0, 0): (0, 1), (0, 1): (0, 1), (0, 2): (0, 1), (0, 3): (0, 1),
                      (0, 4): (1, 0)}


@pytest.mark.parametrize("builder", BUILDERS)
def test_rotated_pose_and_free_space_end(builder):
    counts = _counts(builder, (0.5, 0.5, np.pi / 2), [(2.0, 0.0)], [False])
    assert counts == {(0, 0): (0, 1), (1, 0): (0, 1), (2, 0): (0, 1)}


@pytest.mark.parametrize("builder", BUILDERS)
def test_diagonal_and_knight_move_rays(builder):
    diagonal = _counts(builder, (0.5, 0.5, 0.0), [(3.0, 3.0)], [True])
    assert diagonal == {(0, 0): (0, 1), (1, 1): (0, 1), (2, 2): (0, 1), (3, 3): (1, 0)}
    # two columns, one row: the half-way tie goes away from the start
    knight = _counts(builder, (0.5, 0.5, 0.0), [(2.0, 1.0)], [True])
    assert knight == {(0, 0): (0, 1), (1, 1): (0, 1), (1, 2): (1, 0)}


@pytest.mark.parametrize("builder", BUILDERS)
def test_negative_coordinates_use_floor(builder):
    counts = _counts(builder, (-2.5, -0.5, 0.0), [(-3.0, 0.0)], [True])
    assert counts == {(-1, -3): (0, 1), (-1, -4): (0, 1), (-1, -5): (0, 1), (-1, -6): (1, 0)}


@pytest.mark.parametrize("builder", BUILDERS)
def test_beam_ending_in_the_robot_cell_counts_only_its_end(builder):
    assert _counts(builder, (0.5, 0.5, 0.0), [(0.2, 0.1)], [True]) == {(0, 0): (1, 0)}
    assert _counts(builder, (0.5, 0.5, 0.0), [(0.2, 0.1)], [False]) == {(0, 0): (0, 1)}


@pytest.mark.parametrize("builder", BUILDERS)
def test_beams_of_one_scan_add_up(builder):
    counts = _counts(builder, (0.5, 0.5, 0.0), [(2.0, 0.0), (2.0, 0.0), (-1.0, 0.0)],
                     [True, False, True])
    assert counts == {(0, 0): (0, 3), (0, 1): (0, 2), (0, 2): (1, 1), (0, -1): (1, 0)}


def _line_cells(r0, c0, r1, c1):
    """The documented line model, written out: cell k along the major axis."""
    dr, dc = r1 - r0, c1 - c0
    a, b = max(abs(dr), abs(dc)), min(abs(dr), abs(dc))
    cells = []
    for k in range(a + 1):
        minor = (2 * k * b + a) // (2 * a) if a else 0
        if abs(dc) >= abs(dr):
            cells.append((r0 + np.sign(dr) * minor, c0 + np.sign(dc) * k))
        else:
            cells.append((r0 + np.sign(dr) * k, c0 + np.sign(dc) * minor))
    return cells


@pytest.mark.parametrize("builder", BUILDERS)
def test_every_octant_follows_the_line_model(builder):
    rng = np.random.default_rng(3)
    for _ in range(200):
        end = rng.integers(-40, 41, 2)
        counts = _counts(builder, (0.5, 0.5, 0.0), [(end[1], end[0])], [True])
        cells = _line_cells(0, 0, int(end[0]), int(end[1]))
        expected = {cell: (0, 1) for cell in cells[:-1]}
        expected[cells[-1]] = (1, 0)
        assert counts == expected


def random_case(seed, n_scans=40, n_beams=31, spread=6.0):
    """Random poses around the origin (negative coordinates too) and random beams."""
    rng = np.random.default_rng(seed)
    poses = np.column_stack([rng.uniform(-spread, spread, (n_scans, 2)),
                             rng.uniform(-np.pi, np.pi, n_scans)])
    length = rng.uniform(0.0, 8.0, (n_scans, n_beams))
    angle = rng.uniform(-np.pi, np.pi, (n_scans, n_beams))
    local = np.stack([length * np.cos(angle), length * np.sin(angle)], axis=-1)
    return poses, Beams(local, rng.random((n_scans, n_beams)) < 0.8)


@pytest.mark.parametrize("resolution", [0.1, 0.05, 0.37])
def test_fast_kernel_equals_plain_kernel_on_random_scans(resolution):
    poses, beams = random_case(int(resolution * 100))
    fast = count_grid(poses, beams, resolution)
    plain = plain_count_grid(poses, beams, resolution)
    assert fast.spec == plain.spec
    assert np.array_equal(fast.occupied, plain.occupied)
    assert np.array_equal(fast.empty, plain.empty)
    assert fast.occupied.sum() == beams.hit.sum()
    assert fast.occupied.sum() + fast.empty.sum() > beams.hit.size


def test_bounds_cover_every_end_point_and_grow_a_given_spec():
    poses, beams = random_case(7)
    tight = count_grid(poses, beams, 0.1)
    assert tight.occupied[[0, -1], :].sum() + tight.empty[[0, -1], :].sum() == 0  # margin
    small = GridSpec(0.1, (0.0, 0.0), (5, 5))
    grown = count_grid(poses, beams, 0.1, spec=small)
    assert grown.spec.covers(small) and grown.spec.covers(tight.spec)
    dr = tight.spec.offset[0] - grown.spec.offset[0]
    dc = tight.spec.offset[1] - grown.spec.offset[1]
    h, w = tight.spec.shape
    assert np.array_equal(grown.empty[dr:dr + h, dc:dc + w], tight.empty)
    assert grown.empty.sum() == tight.empty.sum()
    big = grown.spec.union(GridSpec(0.1, (-50.0, -50.0), (1, 1)))
    assert count_grid(poses, beams, 0.1, spec=big).spec == big  # a covering spec is kept


def test_wrong_pose_count_is_refused():
    poses, beams = random_case(1)
    with pytest.raises(ValueError, match="one per scan"):
        count_grid(poses[:-1], beams)
