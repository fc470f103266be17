"""Selection, crossover and mutation (Duckett, section IV.C), as plain functions of ``rng``.

Populations are arrays of shape (P, G): P strings of G floating-point genes (section IV.A).
Every random draw comes from the ``numpy.random.Generator`` passed in; nothing touches
numpy's global state.
"""

from __future__ import annotations

import numpy as np

#: Tolerance for the integer part of an expected count that is a whole number up to rounding.
_EPS = 1e-9


def linear_ranking(fitness: np.ndarray, lambda_max: float = 1.5,
                   lambda_min: float = 0.5) -> np.ndarray:
    """Baker's linear ranking: expected offspring count ``e_l`` of each string (IV.C).

    The population is sorted by fitness (lower is better, as F = MC1 + w MC2); the fittest
    string gets ``lambda_max``, the weakest ``lambda_min``, the others linear interpolation in
    rank (Baker, "Adaptive selection methods for genetic algorithms", ICGA 1985). With
    ``lambda_max + lambda_min = 2`` the counts sum to the population size. Ties are ranked by
    position (stable sort).

    Parameters
    ----------
    fitness : ndarray, shape (P,)
    lambda_max, lambda_min : float

    Returns
    -------
    ndarray, shape (P,)
        ``e_l`` of string ``l`` (in the population's order, not the sorted order).
    """
    fitness = np.asarray(fitness, dtype=float)
    p = len(fitness)
    order = np.argsort(fitness, kind="stable")
    rank = np.empty(p)
    rank[order] = np.arange(p)
    if p == 1:
        return np.ones(1)
    return lambda_max - (lambda_max - lambda_min) * rank / (p - 1)


def remainder_stochastic_sampling(expected: np.ndarray, rng: np.random.Generator,
                                  size: int | None = None) -> np.ndarray:
    """Remainder Stochastic Sampling Without Replacement (IV.C): fill a mating pool.

    Each string ``l`` first gets ``floor(e_l)`` copies, deterministically. The remaining
    ``size - sum(floor(e))`` places are filled by Bernoulli trials with the fractional parts
    as success probabilities (Goldberg, "Genetic Algorithms in Search, Optimization and
    Machine Learning", 1989, ch. 4; Baker, "Reducing bias and inefficiency in the selection
    algorithm", ICGA 1987): the strings are visited in a random order, one trial each, and a
    string that succeeds is added once and never tried again ("without replacement"); the
    visit stops as soon as the pool is full, and if one sweep leaves places open, another
    sweep in a fresh random order runs over the strings not yet chosen. So a string with
    ``e_l = 1.5`` gets 1 or 2 copies, never more, and the pool has exactly ``size`` entries.
    (Stopping when full and re-sweeping pull the realised mean counts slightly towards
    uniform; Baker 1987 measured this bias of the scheme.)

    Parameters
    ----------
    expected : ndarray, shape (P,)
        Expected offspring counts, e.g. from :func:`linear_ranking`; non-negative.
    rng : numpy.random.Generator
    size : int, optional
        Pool size; defaults to ``round(sum(expected))``.

    Returns
    -------
    ndarray of int, shape (size,)
        Indices of the selected strings: the deterministic copies first (in index order),
        then the ones of the random phase in the order they were chosen.
    """
    expected = np.asarray(expected, dtype=float)
    if size is None:
        size = int(round(expected.sum()))
    whole = np.floor(expected + _EPS).astype(np.int64)
    fraction = np.clip(expected - whole, 0.0, 1.0)
    pool = np.repeat(np.arange(len(expected)), whole)[:size]
    missing = size - len(pool)
    if missing > 0 and not np.any(fraction > 0):
        raise ValueError("expected offspring counts leave places that no fraction can fill")
    chosen = _random_phase(fraction, missing, rng)
    return np.concatenate([pool, chosen]).astype(np.int64)


def _random_phase(fraction: np.ndarray, missing: int, rng: np.random.Generator) -> np.ndarray:
    """Pick ``missing`` distinct strings by Bernoulli trials with ``fraction`` (see above)."""
    chosen: list[int] = []
    open_ = np.flatnonzero(fraction > 0)
    while len(chosen) < missing:
        order = rng.permutation(open_)
        wins = order[rng.random(len(order)) < fraction[order]]
        take = wins[: missing - len(chosen)]
        chosen.extend(int(i) for i in take)
        open_ = np.setdiff1d(open_, take)
    return np.asarray(chosen, dtype=np.int64)


def uniform_crossover(pool: np.ndarray, probability: float,
                      rng: np.random.Generator) -> np.ndarray:
    """Multi-site crossover of consecutive pairs (IV.C).

    Strings ``2i`` and ``2i + 1`` of ``pool`` are mated; with ``probability`` (paper: 0.85)
    each site of the two children takes the gene of one parent or the other at random, the
    other child getting the other parent's gene, so the parents are "completely mixed up";
    otherwise both are copied unchanged. An odd last string is copied. Shuffle the pool first
    (see :func:`next_generation`) for random pairs.

    Parameters
    ----------
    pool : ndarray, shape (P, G)
    probability : float
    rng : numpy.random.Generator

    Returns
    -------
    ndarray, shape (P, G)
    """
    pool = np.asarray(pool, dtype=float)
    children = pool.copy()
    pairs = len(pool) // 2
    a, b = pool[0 : 2 * pairs : 2], pool[1 : 2 * pairs : 2]
    crossed = rng.random(pairs) < probability
    swap = (rng.random(a.shape) < 0.5) & crossed[:, None]
    children[0 : 2 * pairs : 2] = np.where(swap, b, a)
    children[1 : 2 * pairs : 2] = np.where(swap, a, b)
    return children


def uniform_genes(shape: tuple[int, ...], bounds: np.ndarray,
                  rng: np.random.Generator) -> np.ndarray:
    """Genes uniform in ``[-bounds, +bounds]`` (IV.A initialisation), ``bounds`` shape (G,)."""
    bounds = np.asarray(bounds, dtype=float)
    return rng.uniform(-1.0, 1.0, size=shape) * bounds


def mutate(population: np.ndarray, bounds: np.ndarray, probability: float,
           rng: np.random.Generator) -> np.ndarray:
    """Replace each gene with ``probability`` (paper: 0.005) by a fresh value drawn as on
    initialisation, uniform in ``[-bounds, +bounds]`` (IV.C).

    Parameters
    ----------
    population : ndarray, shape (P, G)
    bounds : ndarray, shape (G,)
    probability : float
    rng : numpy.random.Generator

    Returns
    -------
    ndarray, shape (P, G)
        A new array; ``population`` is not modified.
    """
    population = np.asarray(population, dtype=float)
    hit = rng.random(population.shape) < probability
    fresh = uniform_genes(population.shape, bounds, rng)
    return np.where(hit, fresh, population)


def next_generation(population: np.ndarray, fitness: np.ndarray, bounds: np.ndarray,
                    rng: np.random.Generator, *, lambda_max: float = 1.5,
                    lambda_min: float = 0.5, crossover_probability: float = 0.85,
                    mutation_probability: float = 0.005, elitism: int = 0) -> np.ndarray:
    """One generation of section IV.C: rank, sample the mating pool, shuffle, cross, mutate.

    With ``elitism = k > 0`` (a variant; the paper has none) the k fittest strings replace
    the last k offspring unchanged.

    Returns
    -------
    ndarray, shape (P, G)
    """
    expected = linear_ranking(fitness, lambda_max, lambda_min)
    pool_idx = remainder_stochastic_sampling(expected, rng, size=len(population))
    pool = population[rng.permutation(pool_idx)]
    children = uniform_crossover(pool, crossover_probability, rng)
    children = mutate(children, bounds, mutation_probability, rng)
    if elitism > 0:
        best = np.argsort(fitness, kind="stable")[:elitism]
        children[len(children) - elitism :] = population[best]
    return children
