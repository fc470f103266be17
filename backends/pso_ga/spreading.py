"""Chromosome of section 3.2.1 (Fig. 5) and the Gaussian error spreading of Eq. 5.

The last M steps are split into L parts. A chromosome is a (6, L) matrix: rows
``(dx, mu_x, dy, mu_y, dtheta, mu_theta)``, one column per part. Step ``j`` of part ``i``
(index ``h_ij = 0 .. n_i - 1`` inside the part) gets the error

    error_ij = D_i exp(-(h_ij - mu_i)**2 / (2 sigma**2)) / (sigma sqrt(2 pi))      (Eq. 5)

per axis, added to its odometry increment; ``sigma`` is constant per axis.
"""

from __future__ import annotations

import numpy as np


#: Rows of the error amounts and of the means in a chromosome.
ERROR_ROWS = (0, 2, 4)
MEAN_ROWS = (1, 3, 5)


def part_bounds(m: int, parts: int) -> np.ndarray:
    """Start indices of the L parts of M steps, shape (L + 1,), last entry ``m``."""
    parts = max(1, min(int(parts), int(m)))
    return np.linspace(0, m, parts + 1).round().astype(np.int64)


def gaussian_weights(h: np.ndarray, mu: float, sigma: float) -> np.ndarray:
    """Eq. 5 weight ``exp(-(h - mu)**2 / (2 sigma**2)) / (sigma sqrt(2 pi))``, shape of ``h``."""
    return np.exp(-((h - mu) ** 2) / (2.0 * sigma * sigma)) / (sigma * np.sqrt(2.0 * np.pi))


def spread(chromosome: np.ndarray, m: int, sigma: np.ndarray) -> np.ndarray:
    """Per-step errors of a chromosome over M steps (Eq. 5).

    Parameters
    ----------
    chromosome : ndarray, shape (6, L)
        Rows ``dx, mu_x, dy, mu_y, dtheta, mu_theta``; means in steps within the part.
    m : int
        Steps M covered.
    sigma : ndarray, shape (3,)
        Eq. 5 sigma per axis, steps.

    Returns
    -------
    ndarray, shape (M, 3)
        Error added to each odometry increment (metres, metres, radians).
    """
    bounds = part_bounds(m, chromosome.shape[1])
    out = np.zeros((m, 3))
    for i in range(len(bounds) - 1):
        h = np.arange(bounds[i + 1] - bounds[i], dtype=float)
        for axis in range(3):
            d, mu = chromosome[2 * axis, i], chromosome[2 * axis + 1, i]
            out[bounds[i]:bounds[i + 1], axis] = d * gaussian_weights(h, mu, sigma[axis])
    return out


def spread_population(population: np.ndarray, m: int, sigma: np.ndarray) -> np.ndarray:
    """:func:`spread` of every chromosome of a population at once: (P, 6, L) -> (P, M, 3)."""
    bounds = part_bounds(m, population.shape[2])
    part = np.repeat(np.arange(len(bounds) - 1), np.diff(bounds))  # part of each step
    h = np.arange(m) - bounds[part]  # index of each step inside its part
    d = population[:, list(ERROR_ROWS)][:, :, part]  # (P, 3, M)
    mu = population[:, list(MEAN_ROWS)][:, :, part]
    s = np.asarray(sigma, dtype=float)[None, :, None]
    w = np.exp(-((h[None, None, :] - mu) ** 2) / (2.0 * s * s)) / (s * np.sqrt(2.0 * np.pi))
    return np.transpose(d * w, (0, 2, 1))


def chromosome_bounds(parts: int, max_error: np.ndarray, part_length: float) -> np.ndarray:
    """Per-gene ``(low, high)`` ranges, shape (2, 6, L) (3.2.2): errors in ``±max_error``,
    means in ``[0, part_length]``."""
    low = np.zeros((6, parts))
    high = np.zeros((6, parts))
    for axis in range(3):
        low[2 * axis], high[2 * axis] = -max_error[axis], max_error[axis]
        high[2 * axis + 1] = part_length
    return np.stack([low, high])


def random_chromosomes(n: int, bounds: np.ndarray, rng: np.random.Generator) -> np.ndarray:
    """Initial population (3.2.2): uniform between the min and max of each gene, (n, 6, L)."""
    return rng.uniform(bounds[0], bounds[1], size=(n,) + bounds.shape[1:])
