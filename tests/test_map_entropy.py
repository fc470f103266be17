"""Mean map entropy: by definition on hand-made clouds, and on a simulated log."""

import numpy as np
import pytest

from evaluation.map_entropy import jittered, map_points, mean_map_entropy, trajectory_map_entropy
from toolkit.sim import simulate


def _gaussian_entropy(covariance: np.ndarray) -> float:
    return 0.5 * np.log((2.0 * np.pi * np.e) ** 2 * np.linalg.det(covariance))


def test_one_cloud_inside_every_neighbourhood_has_its_own_entropy():
    # 400 points in one 5 cm cell far from the origin (within 2 cm of its centre): every
    # point's neighbourhood is the whole cloud, so the mean is the entropy of its
    # (population) covariance, to the digits a small cloud far out leaves.
    rng = np.random.default_rng(3)
    cloud = np.array([1234.525, -987.625]) + 0.04 * rng.random((400, 2)) - 0.02
    result = mean_map_entropy(cloud, cell=0.05, half_width=1, min_neighbours=10, floor=0.0)
    assert result.points == len(cloud) and result.cells == 1
    expected = _gaussian_entropy(np.cov(cloud.T, bias=True))
    assert result.mean == pytest.approx(expected, abs=1e-9)


def test_neighbourhoods_reach_across_cells_with_the_right_offsets():
    # Two points in each of two cells 3 cells apart: with radius 3.5 cells both
    # neighbourhoods hold all four points, with 2.5 each holds its own pair.
    pts = np.array([[0.01, 0.02], [0.03, 0.04], [0.16, 0.02], [0.18, 0.03]])
    both = mean_map_entropy(pts, cell=0.05, half_width=3, min_neighbours=4, floor=0.0)
    assert both.cells == 2
    assert both.mean == pytest.approx(_gaussian_entropy(np.cov(pts.T, bias=True)), abs=1e-9)
    with pytest.raises(ValueError, match="radius 2.5 cells of 0.05 m holds 4 points"):
        mean_map_entropy(pts, cell=0.05, half_width=2, min_neighbours=4)


def test_a_thicker_wall_has_a_higher_entropy():
    rng = np.random.default_rng(0)
    along = rng.uniform(0.0, 5.0, 2000)
    thin = np.column_stack([along, rng.normal(0.0, 0.005, 2000)])
    thick = np.column_stack([along, rng.normal(0.0, 0.02, 2000)])
    assert mean_map_entropy(thin).mean < mean_map_entropy(thick).mean - 0.5


def test_the_true_poses_give_the_crispest_map_and_noise_blurs_it_in_order():
    log = simulate("office-loop", seed=0)
    truth = log.reference.poses
    rng = np.random.default_rng(1)
    figures = [trajectory_map_entropy(log.scans, truth).mean]
    for sigma in (0.01, 0.03):
        noisy = jittered(truth, sigma, sigma / 5, rng)
        figures.append(trajectory_map_entropy(log.scans, noisy).mean)
    assert figures[0] < figures[1] < figures[2]
    # Moving the whole map rigidly moves only the lattice under it: by a third of what 1 cm
    # of noise does at most.
    for angle in (0.1, 0.4, np.pi / 4):
        c, s = np.cos(angle), np.sin(angle)
        turned = np.column_stack([truth[:, :2] @ np.array([[c, s], [-s, c]]) + [3.21, -1.7],
                                  truth[:, 2] + angle])
        moved = trajectory_map_entropy(log.scans, turned).mean
        assert abs(moved - figures[0]) < (figures[1] - figures[0]) / 3


def test_map_points_keeps_the_hits_within_range_in_the_world_frame():
    log = simulate("office-loop", seed=0)
    poses = log.reference.poses
    points = map_points(log.scans, poses, max_range=4.0)
    first = log.scans.points(0)
    first = first[np.hypot(*first.T) <= 4.0]
    c, s = np.cos(poses[0, 2]), np.sin(poses[0, 2])
    expected = first @ np.array([[c, s], [-s, c]]) + poses[0, :2]
    np.testing.assert_allclose(points[: len(first)], expected, atol=1e-12)
    with pytest.raises(ValueError, match="poses for"):
        map_points(log.scans, poses[:-1])


def test_the_mean_is_over_points_not_cells():
    # A tight cloud of 300 points and a wide one of 100, 1 m apart, each inside one cell.
    rng = np.random.default_rng(4)
    tight = np.array([0.025, 0.025]) + 0.01 * rng.random((300, 2)) - 0.005
    wide = np.array([1.025, 0.025]) + 0.04 * rng.random((100, 2)) - 0.02
    result = mean_map_entropy(np.vstack([tight, wide]), half_width=1, floor=0.0)
    expected = (300 * _gaussian_entropy(np.cov(tight.T, bias=True))
                + 100 * _gaussian_entropy(np.cov(wide.T, bias=True))) / 400
    assert result.cells == 2 and result.points == 400
    assert result.mean == pytest.approx(expected, abs=1e-9)
