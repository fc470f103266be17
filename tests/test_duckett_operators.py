"""Selection, crossover and mutation of duckett-ga against their definitions (section IV.C)."""

import numpy as np
import pytest

from backends.duckett_ga import operators


@pytest.mark.parametrize("p", [2, 7, 50, 51])
def test_linear_ranking_sums_to_population_and_has_the_right_ends(p):
    rng = np.random.default_rng(p)
    fitness = rng.normal(size=p)
    e = operators.linear_ranking(fitness, 1.5, 0.5)
    assert e.sum() == pytest.approx(p)
    assert e[np.argmin(fitness)] == pytest.approx(1.5)
    assert e[np.argmax(fitness)] == pytest.approx(0.5)
    by_rank = e[np.argsort(fitness)]
    np.testing.assert_allclose(np.diff(by_rank), -1.0 / (p - 1))  # linear in rank


def test_linear_ranking_other_lambdas_and_lower_is_better():
    e = operators.linear_ranking(np.array([3.0, 1.0, 2.0]), 1.8, 0.2)
    np.testing.assert_allclose(e, [0.2, 1.8, 1.0])


def _counts(pool, p):
    return np.bincount(pool, minlength=p)


@pytest.mark.parametrize("p", [10, 50, 51])
def test_remainder_sampling_fills_exactly_and_allocates_integer_parts(p):
    rng = np.random.default_rng(0)
    e = operators.linear_ranking(rng.normal(size=p))
    whole = np.floor(e + 1e-9)
    for _ in range(300):
        pool = operators.remainder_stochastic_sampling(e, rng)
        counts = _counts(pool, p)
        assert len(pool) == p
        assert np.all(counts >= whole)  # integer parts always allocated
        assert np.all(counts - whole <= 1)  # the random phase picks a string at most once


def test_remainder_sampling_random_phase_never_repeats_even_with_small_fractions():
    # Few places to fill from strings with tiny fractions: forces several sweeps.
    e = np.array([2.0, 2.0, 2.0, 0.1, 0.1, 0.1, 0.1, 0.1, 0.1, 0.1, 0.1, 0.1, 0.1, 0.1, 0.1,
                  0.1, 0.1, 0.1, 0.1, 0.1, 0.1, 0.1, 0.1, 0.1, 0.1, 0.1, 0.1, 0.1, 0.1, 0.1, 0.1,
                  0.1, 0.1, 0.1, 0.1, 0.1, 0.1, 0.1, 0.1, 0.1, 0.1])
    assert e.sum() == pytest.approx(9.8)  # 3.8 expected from 38 tiny fractions for 4 places
    rng = np.random.default_rng(1)
    for _ in range(200):
        pool = operators.remainder_stochastic_sampling(e, rng, size=10)
        counts = _counts(pool, len(e))
        assert len(pool) == 10 and np.all(counts[:3] == 2) and np.all(counts[3:] <= 1)


def test_remainder_sampling_frequencies_follow_expected_counts():
    # Stopping when the pool is full and re-sweeping the unchosen pull the realised means a
    # little towards uniform (the bias Baker 1987 measured for this scheme), but they follow
    # the ranking closely.
    rng = np.random.default_rng(2)
    e = operators.linear_ranking(np.arange(10.0))
    mean = np.mean([_counts(operators.remainder_stochastic_sampling(e, rng), 10)
                    for _ in range(4000)], axis=0)
    np.testing.assert_allclose(mean, e, atol=0.08)
    assert np.all(np.diff(mean) < 0)


def test_remainder_sampling_is_reproducible_and_uses_the_rng():
    e = operators.linear_ranking(np.random.default_rng(0).normal(size=30))
    a = operators.remainder_stochastic_sampling(e, np.random.default_rng(5))
    b = operators.remainder_stochastic_sampling(e, np.random.default_rng(5))
    np.testing.assert_array_equal(a, b)
    draws = {tuple(operators.remainder_stochastic_sampling(e, np.random.default_rng(s)))
             for s in range(10)}
    assert len(draws) > 1


def test_crossover_children_take_each_gene_from_one_parent():
    rng = np.random.default_rng(3)
    pool = rng.normal(size=(20, 40))
    children = operators.uniform_crossover(pool, 1.0, rng)
    for i in range(0, 20, 2):
        a, b = pool[i], pool[i + 1]
        ca, cb = children[i], children[i + 1]
        from_a = ca == a
        assert np.all(from_a | (ca == b))
        np.testing.assert_array_equal(cb, np.where(from_a, b, a))  # complementary child
        assert 0 < from_a.sum() < 40  # mixed at many sites, not a copy


def test_crossover_probability_zero_copies_and_rate_matches():
    rng = np.random.default_rng(4)
    pool = rng.normal(size=(21, 30))
    np.testing.assert_array_equal(operators.uniform_crossover(pool, 0.0, rng), pool)
    big = rng.normal(size=(4000, 30))
    children = operators.uniform_crossover(big, 0.85, rng)
    crossed = np.any(children[0::2] != big[0::2], axis=1)
    assert crossed.mean() == pytest.approx(0.85, abs=0.03)
    odd = operators.uniform_crossover(pool, 1.0, rng)
    np.testing.assert_array_equal(odd[-1], pool[-1])  # an odd last string is copied


def test_mutation_rate_and_bounds():
    rng = np.random.default_rng(5)
    bounds = np.tile([0.02, 0.05], 100)
    population = np.zeros((500, 200))
    mutated = operators.mutate(population, bounds, 0.005, rng)
    hit = mutated != 0
    assert hit.mean() == pytest.approx(0.005, rel=0.1)
    assert np.all(np.abs(mutated) <= bounds)
    assert np.abs(mutated[:, 1::2]).max() > 0.03  # fresh values span each gene's own range
    assert np.all(population == 0)  # input left alone
    np.testing.assert_array_equal(operators.mutate(population, bounds, 0.0, rng), population)


def test_uniform_genes_fill_the_range():
    g = operators.uniform_genes((4000, 2), np.array([0.02, 0.3]), np.random.default_rng(6))
    assert np.all(np.abs(g) <= [0.02, 0.3])
    np.testing.assert_allclose(np.abs(g).max(axis=0), [0.02, 0.3], rtol=0.01)
    np.testing.assert_allclose(g.std(axis=0), np.array([0.02, 0.3]) / np.sqrt(3), rtol=0.05)


def test_next_generation_elitism_keeps_the_best_unchanged():
    rng = np.random.default_rng(7)
    bounds = np.full(10, 0.02)
    population = operators.uniform_genes((12, 10), bounds, rng)
    fitness = rng.normal(size=12)
    nxt = operators.next_generation(population, fitness, bounds, rng, elitism=2,
                                    mutation_probability=1.0)
    best = population[np.argsort(fitness)[:2]]
    np.testing.assert_array_equal(nxt[-2:], best)
    assert nxt.shape == population.shape


def test_next_generation_without_variation_only_resamples():
    rng = np.random.default_rng(8)
    population = rng.normal(size=(50, 6))
    fitness = rng.normal(size=50)
    nxt = operators.next_generation(population, fitness, np.ones(6), rng,
                                    crossover_probability=0.0, mutation_probability=0.0)
    rows = {tuple(r) for r in population}
    assert all(tuple(r) in rows for r in nxt)
    best = tuple(population[np.argmin(fitness)])
    assert sum(tuple(r) == best for r in nxt) >= 1  # floor(1.5) copies of the fittest
