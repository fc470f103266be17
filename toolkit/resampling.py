"""Resampling schemes and the effective sample size, as plain functions of weights and ``rng``.

Shared by the particle filters (the RBPF and FastSLAM). The schemes follow Douc,
Cappé & Moulines, "Comparison of resampling schemes for particle filtering", ISPA 2005, and
filterpy's ``monte_carlo/resampling.py`` — but every random draw comes from the explicit
``numpy.random.Generator``, never numpy's global state. Each returns ``N`` ancestor indices
in ascending order; the expected number of copies of particle ``i`` is ``N w_i`` for all four.
:func:`lineage` traces one particle's path back through the recorded ancestors.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence

import numpy as np


def normalise_log_weights(log_weights: np.ndarray) -> np.ndarray:
    """Normalised weights ``w_i = exp(l_i - max l) / sum_j exp(l_j - max l)``.

    Parameters
    ----------
    log_weights : ndarray, shape (N,)
        Unnormalised log weights (any finite values).

    Returns
    -------
    ndarray, shape (N,)
        Non-negative, summing to 1.
    """
    lw = np.asarray(log_weights, dtype=float)
    w = np.exp(lw - lw.max())
    return w / w.sum()


def effective_sample_size(weights: np.ndarray) -> float:
    """``N_eff = 1 / sum_i w_i²`` of normalised weights (Liu 1996; Grisetti et al. 2007, Eq. 20).

    Parameters
    ----------
    weights : ndarray, shape (N,)
        Normalised weights.

    Returns
    -------
    float
        Between 1 (one particle holds all weight) and N (uniform).
    """
    w = np.asarray(weights, dtype=float)
    return float(1.0 / np.sum(w * w))


def _search(cumulative: np.ndarray, u: np.ndarray) -> np.ndarray:
    cumulative = cumulative.copy()
    cumulative[-1] = 1.0  # guard against rounding: every u < 1 finds a bin
    return np.searchsorted(cumulative, u, side="right")


def systematic(weights: np.ndarray, rng: np.random.Generator) -> np.ndarray:
    """Systematic resampling: one uniform ``u ~ U[0, 1)``, points ``(i + u) / N``.

    Parameters
    ----------
    weights : ndarray, shape (N,)
        Normalised weights.
    rng : numpy.random.Generator

    Returns
    -------
    ndarray of int, shape (N,)
        Ancestor indices, ascending; particle ``i`` gets ``floor(N w_i)`` or ``ceil(N w_i)``
        copies.
    """
    n = len(weights)
    return _search(np.cumsum(weights), (np.arange(n) + rng.random()) / n)


def stratified(weights: np.ndarray, rng: np.random.Generator) -> np.ndarray:
    """Stratified resampling: one independent uniform per stratum, points ``(i + u_i) / N``.

    Parameters and returns as :func:`systematic`.
    """
    n = len(weights)
    return _search(np.cumsum(weights), (np.arange(n) + rng.random(n)) / n)


def multinomial(weights: np.ndarray, rng: np.random.Generator) -> np.ndarray:
    """Multinomial resampling: ``N`` independent draws from the categorical ``w``.

    Parameters and returns as :func:`systematic` (copies are Binomial(N, w_i)).
    """
    n = len(weights)
    return _search(np.cumsum(weights), np.sort(rng.random(n)))


def residual(weights: np.ndarray, rng: np.random.Generator) -> np.ndarray:
    """Residual resampling: ``floor(N w_i)`` copies, the remainder multinomial on the residuals.

    Parameters and returns as :func:`systematic` (Liu & Chen 1998).
    """
    w = np.asarray(weights, dtype=float)
    n = len(w)
    copies = np.floor(n * w).astype(np.int64)
    indices = np.repeat(np.arange(n), copies)
    rest = n - len(indices)
    if rest > 0:
        res = n * w - copies
        extra = _search(np.cumsum(res / res.sum()), np.sort(rng.random(rest)))
        indices = np.sort(np.concatenate([indices, extra]))
    return indices


#: Resampling schemes by their config name.
SCHEMES: dict[str, Callable[[np.ndarray, np.random.Generator], np.ndarray]] = {
    "systematic": systematic, "stratified": stratified, "multinomial": multinomial,
    "residual": residual}


def selective_resample(weights: np.ndarray, rng: np.random.Generator, threshold: float = 0.5,
                       scheme: str = "systematic") -> tuple[np.ndarray | None, float]:
    """Resample only when ``N_eff < threshold * N`` (Grisetti et al. 2007, section IV).

    Parameters
    ----------
    weights : ndarray, shape (N,)
        Normalised weights.
    rng : numpy.random.Generator
        Used only when resampling.
    threshold : float
        Fraction of N (gmapping: 0.5).
    scheme : str
        A key of :data:`SCHEMES`.

    Returns
    -------
    indices : ndarray of int, shape (N,), or None
        Ancestors, or None when no resampling was needed.
    n_eff : float
        The effective sample size of ``weights``.
    """
    n_eff = effective_sample_size(weights)
    if n_eff < threshold * len(weights):
        return SCHEMES[scheme](weights, rng), n_eff
    return None, n_eff


def lineage(history: Sequence[np.ndarray], parents: Sequence[np.ndarray],
            particle: int) -> np.ndarray:
    """Poses of ``particle`` and its ancestors at every recorded step.

    Parameters
    ----------
    history : sequence of ndarray, each shape (N, 3)
        The particles' poses at the end of each step (after its resampling).
    parents : sequence of ndarray of int, each shape (N,)
        ``parents[t][i]``: the particle of step ``t - 1`` that particle ``i`` of step ``t``
        descends from (``arange(N)`` where step ``t`` did not resample).
    particle : int
        Index at the last step, e.g. the best particle.

    Returns
    -------
    ndarray, shape (T, 3)
    """
    out = np.empty((len(history), 3))
    i = particle
    for t in range(len(history) - 1, -1, -1):
        out[t] = history[t][i]
        i = int(parents[t][i])
    return out
