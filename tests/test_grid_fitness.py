"""Duckett fitness: MC1/MC2/F by definition, and the fast evaluator == the plain kernel
whatever its cache holds."""

import numpy as np
import pytest

import toolkit.grid.evaluator as evaluator_module
from toolkit.grid import (
    Beams, CountGrid, FitnessEvaluator, GridSpec, duckett_fitness, grid_fitness, plain_fitness,
    prepare_beams,
)
from toolkit.io import read_carmen


def _grid(occupied, empty):
    occupied, empty = np.asarray(occupied, np.int32), np.asarray(empty, np.int32)
    return CountGrid(GridSpec(1.0, (0.0, 0.0), occupied.shape), occupied, empty)


def test_mc1_mc2_f_by_definition():
    result = grid_fitness(_grid([[0, 2, 0, 0], [0, 0, 0, 1], [0, 0, 0, 0]],
                                [[5, 1, 0, 3], [0, 0, 0, 4], [1, 0, 0, 0]]), weight=0.3)
    assert result.mc1.tolist() == [1 + 1]          # min(2, 1) + min(1, 4)
    assert result.mc2.tolist() == [2 * 3]          # rows 0..1, cols 1..3, inclusive
    assert result.n_occupied.tolist() == [2]
    assert result.f[0] == pytest.approx(2 + 0.3 * 6)


def test_single_occupied_cell_has_area_one_and_empty_map_zero():
    assert grid_fitness(_grid([[0, 0], [0, 7]], [[1, 1], [1, 9]])).mc2.tolist() == [1]
    assert grid_fitness(_grid([[0, 0]], [[3, 3]])).mc2.tolist() == [0]


def _trajectories(seed, n_cand=6, n_scans=60, n_beams=25):
    """A random walk per candidate from a common start, and random beams (negative
    coordinates, no-return beams, hits)."""
    rng = np.random.default_rng(seed)
    steps = np.column_stack([rng.uniform(0.0, 0.3, n_scans - 1), rng.normal(0, 0.05, n_scans - 1),
                             rng.normal(0, 0.2, n_scans - 1)])
    from toolkit import se2

    base = se2.chain(np.array([-3.0, -2.0, 0.5]), steps)
    poses = base[None] + rng.normal(0, 0.03, (n_cand, n_scans, 3)).cumsum(axis=1)
    length = rng.uniform(0.0, 8.0, (n_scans, n_beams))
    angle = np.linspace(-np.pi / 2, np.pi / 2, n_beams)[None].repeat(n_scans, 0)
    local = np.stack([length * np.cos(angle), length * np.sin(angle)], axis=-1)
    return poses, Beams(local, rng.random((n_scans, n_beams)) < 0.85)


def _assert_same(result, expected):
    for name in ("mc1", "mc2", "n_occupied", "f"):
        assert np.array_equal(getattr(result, name), getattr(expected, name)), name


def test_evaluator_equals_plain_on_random_trajectories():
    poses, beams = _trajectories(0)
    result = FitnessEvaluator(beams, resolution=0.1, weight=0.3, cache_bytes=0).evaluate(poses)
    _assert_same(result, plain_fitness(poses, beams, 0.1, 0.3))
    assert result.mc1.dtype == np.int64 and result.f.shape == (6,)
    assert len(set(result.mc1.tolist())) > 1  # the candidates differ


def _children(poses, rng, n_children):
    """GA-like offspring: a parent's prefix up to a random scan, another's suffix after."""
    kids = []
    for _ in range(n_children):
        a, b = rng.integers(0, len(poses), 2)
        cut = rng.integers(1, poses.shape[1])
        kids.append(np.concatenate([poses[a, :cut], poses[b, cut:] + rng.normal(0, 0.01, 3)]))
    return np.array(kids)


def test_cached_evaluator_equals_plain_over_generations():
    poses, beams = _trajectories(1, n_cand=8)
    rng = np.random.default_rng(5)
    evaluator = FitnessEvaluator(beams, checkpoints=6)
    generation = poses
    for _ in range(4):
        mixed = np.concatenate([_children(generation, rng, 8), generation[:2], generation[:1]])
        _assert_same(evaluator.evaluate(mixed), plain_fitness(mixed, beams))
        generation = mixed
    stats = evaluator.stats
    assert stats["reused_scans"] > 0 and stats["result_hits"] == 1 + 3 * 3  # dups, re-sent
    assert stats["checkpoint_scans"] > 0 and len(evaluator.cache) > 0


def test_cache_survives_grid_growth():
    poses, beams = _trajectories(2, n_cand=4)
    evaluator = FitnessEvaluator(beams, checkpoints=5)
    evaluator.evaluate(poses)
    best = poses[int(np.argmin(plain_fitness(poses, beams).f))]
    near = np.array([np.concatenate([best[:30], poses[i, 30:]]) for i in range(4)])
    evaluator.evaluate(near)  # shares the best's prefixes: checkpoints get built
    spec = evaluator.spec
    far = near.copy()
    far[:, 40:, :2] += [25.0, -30.0]  # the grid must grow; the prefixes are still cached
    before = evaluator.stats["reused_scans"]
    _assert_same(evaluator.evaluate(far), plain_fitness(far, beams))
    assert not spec.covers(evaluator.spec) and evaluator.stats["reused_scans"] > before


def test_hash_collisions_never_change_a_result(monkeypatch):
    poses, beams = _trajectories(3, n_cand=5)
    real = evaluator_module.prefix_digests

    def colliding(pool, scans):
        prefix, full = real(pool, scans)
        return [[b"same"] * len(row) for row in prefix], [b"same"] * len(full)

    monkeypatch.setattr(evaluator_module, "prefix_digests", colliding)
    evaluator = FitnessEvaluator(beams, checkpoints=4)
    for shift in (0.0, 0.05):
        moved = poses + shift
        _assert_same(evaluator.evaluate(moved), plain_fitness(moved, beams))


def test_colliding_prefix_of_another_candidate_is_never_a_base(monkeypatch):
    """p and p' share 40 scans, q and q' 10; q's first checkpoint key is forced to collide
    with p's, so building p's checkpoint must not start from q's."""
    poses, beams = _trajectories(6, n_cand=4)  # 60 scans; checkpoints=6: every 10 scans
    p, p2, q, q2 = poses
    p2 = np.concatenate([p[:40], p2[40:]])
    q2 = np.concatenate([q[:10], q2[10:]])
    pool = np.array([p, p2, q, q2])
    real = evaluator_module.prefix_digests

    def colliding(candidates, scans):
        prefix, full = real(candidates, scans)
        return [[b"X"] + row[1:] for row in prefix], full

    monkeypatch.setattr(evaluator_module, "prefix_digests", colliding)
    evaluator = FitnessEvaluator(beams, checkpoints=6)
    _assert_same(evaluator.evaluate(pool), plain_fitness(pool, beams))
    assert evaluator.stats["reused_scans"] == 2 * 40 + 2 * 10


def test_tiny_cache_budget_and_single_trajectory():
    poses, beams = _trajectories(4, n_cand=3)
    evaluator = FitnessEvaluator(beams, cache_bytes=1)
    for _ in range(2):
        _assert_same(evaluator.evaluate(poses), plain_fitness(poses, beams))
    assert len(evaluator.cache) == 0
    one = duckett_fitness(poses[1], beams)
    assert one.f.shape == (1,) and one.mc1[0] == plain_fitness(poses[1], beams).mc1[0]
    with pytest.raises(ValueError, match="scans"):
        evaluator.evaluate(poses[:, :-1])


def test_fast_equals_plain_on_a_real_log_slice(shared_data):
    log = read_carmen(shared_data / "carmen" / "intel-corrected.log.gz")
    beams = prepare_beams(log.scans, beam_step=5, range_cut=8.0)
    sl = slice(0, 200)
    beams = Beams(beams.local[sl], beams.hit[sl])
    rng = np.random.default_rng(0)
    ref = log.reference.poses[sl]
    poses = np.concatenate([ref[None], ref[None] + rng.normal(0, 0.02, (3, 200, 3)).cumsum(1)])
    evaluator = FitnessEvaluator(beams)
    _assert_same(evaluator.evaluate(poses), plain_fitness(poses, beams))
    _assert_same(evaluator.evaluate(poses[::-1]), plain_fitness(poses[::-1], beams))
