"""Evolutionary operators of the global search, sections 3.2.4-3.2.7.

Chromosomes are (6, L) matrices (:mod:`.spreading`); a population is (P, 6, L). All
randomness comes from the ``rng`` passed in.
"""

from __future__ import annotations

import numpy as np

from backends.pso_ga.pareto import tournament


def select_parents(population: int, pairs: int, rng: np.random.Generator) -> np.ndarray:
    """3.2.4: parent pairs drawn uniformly at random, shape (pairs, 2), indices."""
    return rng.integers(0, population, size=(pairs, 2))


def crossover(a: np.ndarray, b: np.ndarray, rng: np.random.Generator, *, probability: float,
              second_half: bool) -> tuple[np.ndarray, np.ndarray]:
    """3.2.5 uniform crossover of two (6, L) parents into two children.

    With probability ``1 - probability`` the children are copies of the parents. Otherwise,
    in the first half of the generations every number comes from either parent with
    probability 0.5; in the second half (Fig. 6) every ``(error, mean)`` pair of an axis in a
    column comes from one parent with probability 0.5. The second child takes the other
    parent's genes.
    """
    if rng.random() >= probability:
        return a.copy(), b.copy()
    if second_half:
        pick = rng.random((3, a.shape[1])) < 0.5
        mask = np.repeat(pick, 2, axis=0)  # rows (2k, 2k+1) share the draw of axis k
    else:
        mask = rng.random(a.shape) < 0.5
    return np.where(mask, a, b), np.where(mask, b, a)


def mutate(chromosome: np.ndarray, bounds: np.ndarray, rng: np.random.Generator, *,
           probability: float, c: float, max_error: np.ndarray, part_length: float) -> np.ndarray:
    """3.2.6 mutation of one (6, L) chromosome (a mutated copy).

    Each column mutates with ``probability``; one of its three ``(error, mean)`` pairs is
    chosen with probability 1/3, and either its error (p 0.5) gets ``U[-c max, c max]`` of that
    axis or its mean gets ``U[-c M/L, c M/L]`` — only if the result stays within ``bounds``
    (2, 6, L); otherwise the gene is left unchanged.
    """
    out = chromosome.copy()
    for col in np.flatnonzero(rng.random(out.shape[1]) < probability):
        axis = int(rng.integers(0, 3))
        if rng.random() < 0.5:
            row, width = 2 * axis, c * max_error[axis]
        else:
            row, width = 2 * axis + 1, c * part_length
        value = out[row, col] + rng.uniform(-width, width)
        if bounds[0, row, col] <= value <= bounds[1, row, col]:
            out[row, col] = value
    return out


def make_offspring(parents: np.ndarray, count: int, bounds: np.ndarray,
                   rng: np.random.Generator, *, crossover_probability: float, second_half: bool,
                   mutation_probability: float, c: float, max_error: np.ndarray,
                   part_length: float) -> np.ndarray:
    """``count`` offspring (count, 6, L) by random parent pairs, crossover and mutation."""
    pairs = select_parents(len(parents), (count + 1) // 2, rng)
    children = []
    for i, j in pairs:
        for child in crossover(parents[i], parents[j], rng, probability=crossover_probability,
                               second_half=second_half):
            children.append(mutate(child, bounds, rng, probability=mutation_probability, c=c,
                                   max_error=max_error, part_length=part_length))
    return np.stack(children[:count])


def select_survivors(parent_keys: np.ndarray, offspring_keys: np.ndarray, size: int, q: int,
                     share: float, rng: np.random.Generator) -> tuple[np.ndarray, np.ndarray]:
    """3.2.7: ``round(share size)`` survivors by q-tournaments among the offspring, the rest
    among the parents; lower key wins (keys from :func:`.pareto.scalar_order` over parents and
    offspring together, so that ranks are comparable).

    Returns
    -------
    indices into the parents, indices into the offspring
    """
    n_off = int(round(share * size))
    return (tournament(parent_keys, size - n_off, q, rng),
            tournament(offspring_keys, n_off, q, rng))


def keep_elite(ip: np.ndarray, io: np.ndarray, parent_keys: np.ndarray,
               offspring_keys: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Elitism (not in the paper): the best of parents and offspring (lowest key) survives.

    If the survivor indices ``ip`` (parents) and ``io`` (offspring) of
    :func:`select_survivors` miss it, it takes the first slot of its own group; the
    population size is unchanged.
    """
    ip, io = ip.copy(), io.copy()
    best_p, best_o = int(np.argmin(parent_keys)), int(np.argmin(offspring_keys))
    if parent_keys[best_p] <= offspring_keys[best_o]:
        if best_p not in ip and len(ip):
            ip[0] = best_p
    elif best_o not in io and len(io):
        io[0] = best_o
    return ip, io
