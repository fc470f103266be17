"""The fitness benchmark: its GA-like population, its registry entry, a small real run."""

import numpy as np
import pytest

from toolkit import se2
from toolkit.errors import DatasetNotFoundError
from toolkit.grid.benchmark import bench_fitness, perturbed_trajectories, segment_index
from toolkit.runner.benchmarks import get_benchmark
from toolkit.types import Trajectory


def _path():
    steps = np.tile([0.25, 0.0, 0.05], (99, 1))
    return Trajectory.from_increments(np.arange(100.0), steps, np.array([1.0, 2.0, 0.3])).poses


def test_segments_are_three_metres_of_travel():
    increments = se2.between(_path()[:-1], _path()[1:])
    segments = segment_index(increments)
    assert segments[0] == 0 and segments[11] == 0 and segments[12] == 1  # 12 x 0.25 m = 3 m
    assert np.all(np.diff(segments) >= 0) and segments[-1] == int(98 * 0.25 // 3.0)


def test_perturbation_scales_each_segment_within_two_percent():
    poses = _path()
    increments = se2.between(poses[:-1], poses[1:])
    segments = segment_index(increments)
    zero = perturbed_trajectories(poses[0], increments, segments, np.zeros((1, 9, 2)))
    assert np.allclose(zero[0], poses)
    genes = np.random.default_rng(0).uniform(-0.02, 0.02, (3, segments.max() + 1, 2))
    out = perturbed_trajectories(poses[0], increments, segments, genes)
    for p in range(3):
        inc = se2.between(out[p, :-1], out[p, 1:])
        ratio_d = np.hypot(inc[:, 0], inc[:, 1]) / np.hypot(increments[:, 0], increments[:, 1])
        ratio_a = inc[:, 2] / increments[:, 2]
        assert np.allclose(ratio_d, 1 + genes[p, segments, 0])
        assert np.allclose(ratio_a, 1 + genes[p, segments, 1])
    assert np.array_equal(out[:, 0], np.repeat(poses[:1], 3, axis=0))


def test_fitness_is_a_registered_benchmark():
    bench = get_benchmark("fitness")
    assert bench.name == "fitness" and "freiburg-079" in bench.description


def test_missing_log_is_a_clear_error(tmp_path, monkeypatch):
    monkeypatch.setenv("SLAMKIT_DATA", str(tmp_path))
    with pytest.raises(DatasetNotFoundError, match="freiburg-079"):
        bench_fitness(population=2, repeats=1)


def test_small_benchmark_run(shared_data):
    out = bench_fitness(population=4, repeats=1)
    assert out["matches_plain"] is True
    assert out["scans"] == 4791 and out["beams_per_scan"] == 72 and out["population"] == 4
    assert out["ms_per_candidate"] > 0 and out["plain_ms_per_candidate"] > 0
    assert out["readings_per_s"] == pytest.approx(4 * 4791 * 72 / (out["ms_per_candidate"] * 4e-3))
    assert 0.0 < out["cached_traced_fraction"] < 1.0
