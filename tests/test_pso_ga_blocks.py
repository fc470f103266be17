"""pso-ga building blocks against their definitions (Omranpour & Shiry, Eq. 1-5, 3.2.4-3.2.7)."""

import numpy as np
import pytest

from backends.pso_ga import local_search, loop_detector, operators, pareto, spreading
from toolkit import se2
from toolkit.grid.spec import GridSpec


# --- Local search (3.1) ------------------------------------------------------------------

def test_pso_update_is_eq_3_and_4():
    rng = np.random.default_rng(7)
    p, v = rng.normal(size=(4, 3)), rng.normal(size=(4, 3))
    pbest, gbest = rng.normal(size=(4, 3)), rng.normal(size=3)
    p_new, v_new = local_search.pso_update(p, v, pbest, gbest, np.random.default_rng(1), 0.6,
                                           2.0, 2.0)
    replay = np.random.default_rng(1)
    r1, r2 = replay.random((4, 3)), replay.random((4, 3))
    expected_v = 0.6 * v + 2.0 * r1 * (pbest - p) + 2.0 * r2 * (gbest - p)
    np.testing.assert_allclose(v_new, expected_v)
    np.testing.assert_allclose(p_new, p + expected_v)


def test_pso_at_rest_on_its_bests_does_not_move():
    p = np.ones((3, 3))
    p_new, v_new = local_search.pso_update(p, np.zeros((3, 3)), p, p[0], np.random.default_rng(0),
                                           0.5)
    np.testing.assert_array_equal(p_new, p)
    np.testing.assert_array_equal(v_new, 0.0)


def test_pso_search_finds_the_maximum_inside_the_cube():
    target = np.array([0.02, -0.01, 0.005])
    bounds = np.array([0.05, 0.05, 0.02])
    best, f = local_search.pso_search(lambda q: -np.sum((q - target) ** 2, axis=1), bounds,
                                      np.random.default_rng(3), particles=10, iterations=40,
                                      w=0.5, c1=2.0, c2=2.0)
    np.testing.assert_allclose(best, target, atol=2e-3)
    assert np.all(np.abs(best) <= bounds)


def test_cell_keys_follow_the_grid_lattice():
    pts = np.array([[0.0, 0.0], [0.049, -0.001], [1.23, 4.56], [-3.3, 2.2]])
    keys = local_search.cell_keys(pts, 0.05)
    spec = GridSpec(0.05, (0.0, 0.0), (1, 1))
    rows, cols = spec.cell_of(pts)
    np.testing.assert_array_equal(keys, rows * 2**32 + cols)


def test_eq1_counts_occupied_cells_after_insertion():
    map_keys, counts = np.array([1, 2, 3], np.int64), np.array([1, 2, 3])
    scan = np.array([2, 2, 5, 6], np.int64)  # two new cells
    assert local_search.eq1_score(map_keys, counts, scan) == -5.0
    assert local_search.eq1_score(np.empty(0, np.int64), np.empty(0), scan) == -3.0


def test_eq2_is_mean_observations_per_occupied_cell():
    map_keys, counts = np.array([1, 2, 3], np.int64), np.array([1, 2, 3])
    scan = np.array([2, 2, 5, 6], np.int64)
    assert local_search.eq2_score(map_keys, counts, scan) == pytest.approx((6 + 4) / 5)
    assert local_search.eq2_score(np.empty(0, np.int64), np.empty(0), np.empty(0, np.int64)) == 0


def test_step_score_prefers_the_true_correction():
    wall = np.stack([np.full(40, 2.0), np.linspace(-1, 1, 40)], axis=1)
    keys, counts = np.unique(local_search.cell_keys(wall, 0.05), return_counts=True)
    increment = np.array([0.25, 0.0, 0.0])  # true pose (0, 0, 0) -> measured +0.25 m ahead
    local = wall - [0.0, 0.0]
    score = local_search.step_score("eq1", np.array([-0.25, 0, 0]), increment - [0.1, 0, 0],
                                    local, keys, counts, 0.05)
    better, worse = score(np.array([[0.1, 0.0, 0.0], [0.0, 0.0, 0.0]]))
    assert better > worse


@pytest.mark.parametrize("kind, window", [("eq1", False), ("eq2", False), ("eq1", True),
                                          ("eq2", True)])
def test_batch_step_score_equals_the_definitions(kind, window):
    rng = np.random.default_rng(7)
    world = rng.uniform(-3, 3, (300, 2))
    keys, counts = np.unique(local_search.cell_keys(world, 0.05), return_counts=True)
    hits = rng.uniform(-2, 2, (80, 2))
    prev, inc = np.array([0.1, -0.2, 0.3]), np.array([0.2, 0.05, 0.1])
    deltas = rng.uniform(-0.05, 0.05, (12, 3))
    got = local_search.step_score(kind, prev, inc, hits, keys, counts, 0.05, window)(deltas)
    rows, cols = local_search.split_keys(keys)
    fn = local_search.eq1_score if kind == "eq1" else local_search.eq2_score
    want = []
    for d in deltas:
        scan = local_search.cell_keys(se2.transform_points(se2.compose(prev, inc + d), hits), 0.05)
        r, c = local_search.split_keys(scan)
        inside = ((rows >= r.min()) & (rows <= r.max()) & (cols >= c.min()) & (cols <= c.max())
                  if window else np.ones(len(keys), bool))
        want.append(fn(keys[inside], counts[inside], scan))
    np.testing.assert_allclose(got, want, rtol=1e-12)


# --- Spreading (Eq. 5) ---------------------------------------------------------------------

def test_population_spread_equals_spread_per_chromosome():
    rng = np.random.default_rng(5)
    bounds = spreading.chromosome_bounds(7, np.array([0.3, 0.3, 0.08]), 57 / 7)
    pop = spreading.random_chromosomes(6, bounds, rng)
    sigma = np.array([2.0, 1.5, 3.0])
    batch = spreading.spread_population(pop, 57, sigma)
    assert batch.shape == (6, 57, 3)
    for c, e in zip(pop, batch):
        np.testing.assert_allclose(e, spreading.spread(c, 57, sigma), atol=1e-15)


def test_gaussian_weights_are_eq_5():
    h = np.arange(5.0)
    w = spreading.gaussian_weights(h, 2.0, 1.5)
    np.testing.assert_allclose(w, np.exp(-(h - 2) ** 2 / 4.5) / (1.5 * np.sqrt(2 * np.pi)))


def test_spread_puts_each_parts_error_on_its_steps():
    m, parts = 40, 2
    chrom = np.zeros((6, parts))
    chrom[0] = [0.2, -0.1]     # dx of each part
    chrom[1] = [10.0, 10.0]    # mu_x, centre of each 20-step part
    chrom[4, 1] = 0.05         # dtheta of part 2
    chrom[5, 1] = 5.0
    sigma = np.array([3.0, 3.0, 2.0])
    err = spreading.spread(chrom, m, sigma)
    assert err.shape == (m, 3)
    h = np.arange(20.0)
    np.testing.assert_allclose(err[:20, 0], 0.2 * spreading.gaussian_weights(h, 10, 3))
    np.testing.assert_allclose(err[20:, 0], -0.1 * spreading.gaussian_weights(h, 10, 3))
    np.testing.assert_allclose(err[:20, 2], 0.0)
    np.testing.assert_allclose(err[:, 1], 0.0)
    # a Gaussian well inside its part carries (almost) the whole error of the part
    assert err[:20, 0].sum() == pytest.approx(0.2, rel=1e-3)
    assert err[20:, 2].sum() == pytest.approx(0.05, rel=1e-2)


def test_initial_chromosomes_lie_in_their_ranges():
    bounds = spreading.chromosome_bounds(4, np.array([0.3, 0.2, 0.1]), 12.5)
    pop = spreading.random_chromosomes(200, bounds, np.random.default_rng(0))
    assert pop.shape == (200, 6, 4)
    assert np.all(pop >= bounds[0]) and np.all(pop <= bounds[1])
    assert pop[:, 1].max() > 10 and pop[:, 0].min() < -0.25


# --- Pareto ranking and tournaments ----------------------------------------------------

def test_nondominated_fronts():
    obj = np.array([[3, 1], [1, 3], [2, 2], [1, 1], [0, 0], [2, 0.5]])
    # (1, 1) and (2, 0.5) are dominated only by the first front; (0, 0) also by them.
    np.testing.assert_array_equal(pareto.nondominated_ranks(obj), [0, 0, 0, 1, 2, 1])
    assert pareto.dominates(obj[2], obj[3]) and not pareto.dominates(obj[0], obj[1])


def test_scalar_order_keeps_front_order():
    obj = np.array([[3, 1], [1, 3], [2, 2], [1, 1], [0, 0]])
    key = pareto.scalar_order(obj, "pareto")
    ranks = pareto.nondominated_ranks(obj)
    assert np.all(np.diff(ranks[np.argsort(key)]) >= 0)
    np.testing.assert_array_equal(np.argsort(pareto.scalar_order(obj, "weighted_sum"))[:3] < 3,
                                  True)


def test_tournament_winner_is_the_best_entrant():
    keys = np.random.default_rng(0).normal(size=30)
    won = pareto.tournament(keys, 50, 5, np.random.default_rng(4))
    entrants = np.random.default_rng(4).integers(0, 30, size=(50, 5))
    np.testing.assert_array_equal(won, entrants[np.arange(50), np.argmin(keys[entrants], 1)])
    assert pareto.tournament(keys, 100, 200, np.random.default_rng(1)).tolist() == [
        int(np.argmin(keys))] * 100


# --- Operators (3.2.4-3.2.7) --------------------------------------------------------------

def _parents(L=50):
    return np.zeros((6, L)), np.ones((6, L))


def test_crossover_without_probability_copies():
    a, b = _parents()
    c1, c2 = operators.crossover(a, b, np.random.default_rng(0), probability=0.0,
                                 second_half=False)
    np.testing.assert_array_equal(c1, a)
    np.testing.assert_array_equal(c2, b)


def test_crossover_first_half_mixes_every_number():
    a, b = _parents()
    c1, c2 = operators.crossover(a, b, np.random.default_rng(0), probability=1.0,
                                 second_half=False)
    np.testing.assert_array_equal(c1 + c2, 1.0)  # complementary children
    assert 0.35 < c1.mean() < 0.65
    assert np.any(c1[0] != c1[1])  # error and mean of an axis drawn apart


def test_crossover_second_half_moves_pairs_together():
    a, b = _parents()
    c1, c2 = operators.crossover(a, b, np.random.default_rng(0), probability=1.0,
                                 second_half=True)
    np.testing.assert_array_equal(c1 + c2, 1.0)
    for axis in range(3):
        np.testing.assert_array_equal(c1[2 * axis], c1[2 * axis + 1])
    assert 0.3 < c1.mean() < 0.7


def test_mutation_changes_one_gene_per_column_within_its_step():
    bounds = spreading.chromosome_bounds(400, np.array([0.3, 0.3, 0.1]), 10.0)
    chrom = (bounds[0] + bounds[1]) / 2
    max_err = np.array([0.3, 0.3, 0.1])
    out = operators.mutate(chrom, bounds, np.random.default_rng(0), probability=1.0, c=0.1,
                           max_error=max_err, part_length=10.0)
    diff = out - chrom
    assert np.all(np.count_nonzero(diff, axis=0) == 1)
    step = np.array([0.03, 1.0, 0.03, 1.0, 0.01, 1.0])[:, None]
    assert np.all(np.abs(diff) <= step)
    assert len({int(np.flatnonzero(d)[0]) for d in diff.T}) == 6  # all six genes get chosen
    assert np.array_equal(operators.mutate(chrom, bounds, np.random.default_rng(0),
                                           probability=0.0, c=0.1, max_error=max_err,
                                           part_length=10.0), chrom)


def test_mutation_rejects_a_step_that_leaves_the_range():
    bounds = spreading.chromosome_bounds(2000, np.array([0.3, 0.3, 0.1]), 10.0)
    at_edge = bounds[1].copy()
    out = operators.mutate(at_edge, bounds, np.random.default_rng(0), probability=1.0, c=0.1,
                           max_error=np.array([0.3, 0.3, 0.1]), part_length=10.0)
    assert np.all(out <= bounds[1]) and np.all(out >= bounds[0])
    assert np.any(out < at_edge)  # steps back into the range are taken


def test_offspring_and_survivor_counts():
    bounds = spreading.chromosome_bounds(3, np.array([0.3, 0.3, 0.1]), 5.0)
    rng = np.random.default_rng(0)
    parents = spreading.random_chromosomes(10, bounds, rng)
    off = operators.make_offspring(parents, 70, bounds, rng, crossover_probability=0.8,
                                   second_half=False, mutation_probability=0.05, c=0.1,
                                   max_error=np.array([0.3, 0.3, 0.1]), part_length=5.0)
    assert off.shape == (70, 6, 3)
    assert np.all(off >= bounds[0]) and np.all(off <= bounds[1])
    ip, io = operators.select_survivors(np.arange(10.0), np.arange(70.0), 10, 5, 0.8, rng)
    assert (len(ip), len(io)) == (2, 8)
    assert ip.max() < 10 and io.max() < 70


# --- Loop detector ---------------------------------------------------------------------------

def _old_wall():
    wall = np.stack([np.full(60, 3.0), np.linspace(-1.5, 1.5, 60)], axis=1)
    return wall, np.unique(local_search.cell_keys(wall, 0.05)), np.unique(
        local_search.cell_keys(wall, loop_detector.COARSE_CELL))


def test_detector_sees_a_revisit_whose_scan_misses_the_old_obstacles():
    wall, fine, coarse = _old_wall()
    old_positions = np.array([[0.0, 0.0], [5.0, 5.0]])
    kw = dict(radius=1.0, min_footprint=0.5, max_match=0.6)
    shifted = loop_detector.detect(np.array([0.2, 0.0]), wall + [0.3, 0.0], old_positions,
                                   fine, coarse, 0.05, **kw)
    assert shifted.loop and shifted.old_step == 0 and shifted.match < 0.1
    aligned = loop_detector.detect(np.array([0.2, 0.0]), wall, old_positions, fine, coarse, 0.05,
                                   **kw)
    assert not aligned.loop and aligned.match == 1.0
    elsewhere = loop_detector.detect(np.array([2.5, 2.5]), wall + [0.3, 0], old_positions, fine,
                                     coarse, 0.05, **kw)
    assert not elsewhere.loop and elsewhere.old_step == -1
    new_region = loop_detector.detect(np.array([0.2, 0.0]), wall + [0.0, 10.0], old_positions,
                                      fine, coarse, 0.05, **kw)
    assert not new_region.loop and new_region.footprint == 0.0


def test_eq2_ranks_like_eq1_on_a_fixed_map_part():
    # S, N and the hit count K are fixed within a step: Eq. 2 = (S + K) / (N + new), Eq. 1 =
    # -(N + new); both order candidates by ``new``.
    rng = np.random.default_rng(2)
    map_keys, counts = np.unique(rng.integers(0, 200, 150), return_counts=True)
    scans = [rng.integers(0, 300, 40) for _ in range(20)]
    e1 = [local_search.eq1_score(map_keys, counts, s) for s in scans]
    e2 = [local_search.eq2_score(map_keys, counts, s) for s in scans]
    assert np.all(np.sign(np.subtract.outer(e1, e1)) == np.sign(np.subtract.outer(e2, e2)))


def test_scan_window_restricts_the_map_part_to_the_scans_box():
    far = np.array([[50.0, 50.0]] * 5)
    wall = np.stack([np.full(20, 2.0), np.linspace(-0.5, 0.5, 20)], axis=1)
    keys, counts = np.unique(local_search.cell_keys(np.vstack([far, wall]), 0.05),
                             return_counts=True)
    args = (np.zeros(3), np.zeros(3), wall, keys, counts, 0.05)
    whole = local_search.step_score("eq1", *args)(np.zeros((1, 3)))[0]
    window = local_search.step_score("eq1", *args, scan_window=True)(np.zeros((1, 3)))[0]
    assert whole == window - 1  # the far cell lies outside the scan's box
    rows, cols = local_search.split_keys(keys)
    np.testing.assert_array_equal(rows * 2**32 + cols, keys)


def test_keep_elite_puts_the_best_back_without_changing_the_size():
    parent_keys, offspring_keys = np.array([3.0, 0.5, 2.0]), np.array([1.0, 4.0, 0.9])
    ip, io = operators.keep_elite(np.array([0, 2]), np.array([0, 1]), parent_keys,
                                  offspring_keys)
    np.testing.assert_array_equal(ip, [1, 2])   # the best parent (0.5) replaced slot 0
    np.testing.assert_array_equal(io, [0, 1])
    ip, io = operators.keep_elite(np.array([0]), np.array([0, 1]), parent_keys + 1.0,
                                  offspring_keys)
    np.testing.assert_array_equal(io, [2, 1])   # the best offspring (0.9) wins overall
    ip, io = operators.keep_elite(np.array([1, 0]), np.array([0]), parent_keys, offspring_keys)
    np.testing.assert_array_equal(ip, [1, 0])   # already there: unchanged
