"""Segmentation and correction factors of duckett-ga (sections III (ii)-(iii), IV.A)."""

import numpy as np
import pytest
from helpers import random_walk

from backends.duckett_ga import segments
from toolkit import se2


def _odometry(n=400, seed=0):
    return random_walk(n, seed=seed, step=0.3).increments()


def test_segments_hold_three_metres_of_travel():
    odo = _odometry()
    seg = segments.segment_odometry(odo, 3.0)
    travel_before = np.concatenate([[0.0], np.cumsum(seg.step_lengths)[:-1]])
    np.testing.assert_array_equal(seg.index, np.floor(travel_before / 3.0).astype(int))
    assert seg.count == int(np.floor(travel_before[-1] / 3.0)) + 1
    assert np.all(np.diff(seg.index) >= 0)
    # Every full segment ends within one step of 3 m.
    assert np.all(np.abs(seg.lengths[:-1] - 3.0) <= seg.step_lengths.max())
    assert seg.lengths.sum() == pytest.approx(seg.step_lengths.sum())
    assert seg.genes == 2 * seg.count


def test_segments_rotations_in_place_and_skipped_segments():
    odo = np.array([[1.0, 0, 0], [0, 0, 0.5], [2.5, 0, 0], [7.0, 0, 0], [0.2, 0, 0.1]])
    seg = segments.segment_odometry(odo, 3.0)
    # travel before: 0, 1, 1, 3.5, 10.5 -> raw 0, 0, 0, 1, 3 -> compacted 0, 0, 0, 1, 2
    np.testing.assert_array_equal(seg.index, [0, 0, 0, 1, 2])
    assert seg.count == 3
    short = segments.segment_odometry(odo[:2], 3.0)
    assert short.count == 1


def test_zero_corrections_reproduce_dead_reckoning_exactly():
    odo = _odometry()
    start = np.array([1.0, -2.0, 0.3])
    for mode in segments.ROTATION_MODES:
        seg = segments.segment_odometry(odo)
        poses = segments.candidate_trajectories(odo, start, seg, np.zeros((3, seg.genes)), mode)
        assert poses.shape == (3, len(odo) + 1, 3)
        for p in poses:
            np.testing.assert_array_equal(p, se2.chain(start, odo))


def test_corrections_scale_translation_and_rotation_of_their_segment():
    odo = _odometry()
    seg = segments.segment_odometry(odo)
    chrom = np.zeros(seg.genes)
    chrom[2 * 3], chrom[2 * 3 + 1] = 0.02, -0.01  # segment 3 only
    inc = segments.corrected_increments(odo, seg, chrom)
    in3 = seg.index == 3
    np.testing.assert_allclose(inc[in3, :2], odo[in3, :2] * 1.02)
    np.testing.assert_allclose(inc[in3, 2], odo[in3, 2] * 0.99)
    np.testing.assert_array_equal(inc[~in3], odo[~in3])
    add = segments.corrected_increments(odo, seg, chrom, "additive")
    np.testing.assert_allclose(add[in3, 2], odo[in3, 2] - 0.01 * seg.step_lengths[in3])


def test_population_chain_matches_se2_chain_per_string():
    odo = _odometry(200, seed=1)
    seg = segments.segment_odometry(odo)
    rng = np.random.default_rng(0)
    chrom = rng.uniform(-0.02, 0.02, (5, seg.genes))
    start = np.array([0.5, 0.2, -1.0])
    poses = segments.candidate_trajectories(odo, start, seg, chrom)
    for c, p in zip(chrom, poses):
        expected = se2.chain(start, segments.corrected_increments(odo, seg, c))
        np.testing.assert_allclose(p, expected, atol=1e-12)


@pytest.mark.parametrize("mode", segments.ROTATION_MODES)
def test_known_correction_is_recovered_by_the_inverse(mode):
    odo = _odometry(300, seed=2)
    seg = segments.segment_odometry(odo)
    rng = np.random.default_rng(1)
    truth = rng.uniform(-0.05, 0.05, seg.genes)
    corrected = segments.corrected_increments(odo, seg, truth, mode)
    np.testing.assert_allclose(segments.fit_corrections(odo, corrected, seg, mode), truth,
                               atol=1e-12)
    # ... also from the chained trajectory, as from a reference.
    traj = segments.candidate_trajectories(odo, np.zeros(3), seg, truth, mode)[0]
    np.testing.assert_allclose(
        segments.fit_corrections(odo, se2.between(traj[:-1], traj[1:]), seg, mode), truth,
        atol=1e-9)


def test_gene_bounds_interleave():
    np.testing.assert_array_equal(segments.gene_bounds(2, 0.02, 0.05), [0.02, 0.05, 0.02, 0.05])


def test_unknown_rotation_mode_is_an_error():
    odo = _odometry(20)
    seg = segments.segment_odometry(odo)
    with pytest.raises(ValueError, match="rotation_mode"):
        segments.corrected_increments(odo, seg, np.zeros(seg.genes), "sideways")
