"""Particle optimisation after weighting: firefly (the paper), gradient descent, ACO_R.

Every optimiser moves particle poses and re-weights them. A particle's brightness (firefly) or
quality (ACO_R) is its log weight ``log w_i``; moving particle ``i`` from ``x`` to ``x'``
changes it by ``log p(z | m_i, x') - log p(z | m_i, x)`` (re-weighting after moving). Scores
come from ``score(poses, owners)``: the scan log-likelihood of ``poses[m]`` against the map of
particle ``owners[m]``. All three use the same budget of likelihood evaluations per step,
:func:`evaluation_budget` — the firefly's ``iterations x (N - 1)``.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from toolkit import se2

#: ``score(poses (M, 3), owners (M,)) -> log-likelihood (M,)``.
Score = Callable[[np.ndarray, np.ndarray], np.ndarray]


@dataclass
class Swarm:
    """Particle poses with their log weights and current scan log-likelihoods.

    Attributes
    ----------
    poses : ndarray, shape (N, 3)
    log_weights : ndarray, shape (N,)
    log_likelihood : ndarray, shape (N,)
        ``log p(z | m_i, poses[i])``.
    evaluations : int
        Likelihood evaluations spent so far.
    """

    poses: np.ndarray
    log_weights: np.ndarray
    log_likelihood: np.ndarray
    evaluations: int = 0

    def move(self, index: np.ndarray, poses: np.ndarray, log_likelihood: np.ndarray) -> None:
        """Move particles ``index`` to ``poses`` and re-weight them by the likelihood change."""
        self.log_weights[index] += log_likelihood - self.log_likelihood[index]
        self.log_likelihood[index] = log_likelihood
        self.poses[index] = poses
        self.poses[index, 2] = se2.wrap_angle(self.poses[index, 2])


def evaluation_budget(n: int, iterations: int) -> int:
    """Likelihood evaluations per step: the firefly's ``iterations x (N - 1)``."""
    return iterations * max(n - 1, 0)


def pose_difference(target: np.ndarray, poses: np.ndarray) -> np.ndarray:
    """``target - poses`` with the heading difference wrapped, shape (N, 3)."""
    d = target - poses
    d[..., 2] = se2.wrap_angle(d[..., 2])
    return d


def firefly_step(poses: np.ndarray, best: int, beta0: float, gamma: float, alpha: float,
                 rng: np.random.Generator) -> np.ndarray:
    """One move of the improved firefly algorithm, Eq. 8-9 of the paper.

    ``beta = beta0 exp(-gamma r²)`` with ``r`` the distance (x, y, theta; theta wrapped) from
    ``x_a`` to ``pbest`` (Eq. 8); ``x_a <- x_a + beta (pbest - x_a) + alpha (rand - 1/2)`` with
    ``rand ~ U[0, 1)`` per coordinate (Eq. 9). ``pbest`` itself stays.

    Parameters
    ----------
    poses : ndarray, shape (N, 3)
    best : int
        Index of pbest, the brightest (highest-weight) particle.
    beta0, gamma, alpha : float
    rng : numpy.random.Generator

    Returns
    -------
    ndarray, shape (N, 3)
        New poses (row ``best`` unchanged), headings wrapped.
    """
    diff = pose_difference(poses[best], poses)
    beta = beta0 * np.exp(-gamma * np.sum(diff * diff, axis=1))
    moved = poses + beta[:, None] * diff + alpha * (rng.random(poses.shape) - 0.5)
    moved[best] = poses[best]
    moved[:, 2] = se2.wrap_angle(moved[:, 2])
    return moved


def firefly(swarm: Swarm, score: Score, rng: np.random.Generator, iterations: int = 10,
            beta0: float = 1.0, gamma: float = 1.0, alpha: float = 0.001) -> Swarm:
    """The paper's particle optimisation (section III.C): ``iterations`` firefly moves toward
    the current pbest, each followed by re-weighting the moved particles (``N - 1`` scores)."""
    n = len(swarm.poses)
    for _ in range(iterations):
        best = int(np.argmax(swarm.log_weights))
        others = np.flatnonzero(np.arange(n) != best)
        moved = firefly_step(swarm.poses, best, beta0, gamma, alpha, rng)[others]
        swarm.move(others, moved, score(moved, others))
        swarm.evaluations += len(others)
    return swarm


def gradient_descent(swarm: Swarm, score: Score, budget: int, step: float = 0.01,
                     theta_scale: float = 0.5, delta: float = 0.002) -> Swarm:
    """Normalised steepest descent with backtracking on the scan-match cost ``-log p(z|m,x)``.

    Per round, each particle spends 4 evaluations: a forward-difference gradient ``g``
    (steps ``delta`` in x, y and ``theta_scale delta`` in theta), then a trial
    ``x - eta D² g / |D g|`` with ``D = diag(1, 1, theta_scale)``, kept only if the cost falls,
    else ``eta`` halves (Nocedal & Wright, *Numerical Optimization*, ch. 3, steepest descent
    with backtracking). Rounds continue until ``budget`` would be exceeded (the last round
    covers as many particles as it allows).

    Parameters
    ----------
    swarm : Swarm
    score : Score
    budget : int
        Evaluations, e.g. :func:`evaluation_budget`.
    step : float
        First step length ``eta`` (m; theta counts ``theta_scale`` rad per m).
    theta_scale : float
        rad per m in the step metric.
    delta : float
        Finite-difference step, m.
    """
    n = len(swarm.poses)
    scale = np.array([1.0, 1.0, theta_scale])
    eta = np.full(n, step)
    left = budget
    while left >= 4:
        idx = np.arange(min(n, left // 4))
        x, f0 = swarm.poses[idx], -swarm.log_likelihood[idx]
        # (particle, axis, 3), scored in one batch, a particle's three probes in a row: they
        # read the same map cells
        probes = np.repeat(x[:, None], 3, axis=1)
        probes[:, [0, 1, 2], [0, 1, 2]] += delta * scale
        f = -score(probes.reshape(-1, 3), np.repeat(idx, 3)).reshape(len(idx), 3)
        grad = (f - f0[:, None]) / (delta * scale)
        direction = grad * scale**2  # steepest descent in the metric diag(1, 1, 1/scale²)
        norm = np.linalg.norm(grad * scale, axis=1)
        norm[norm == 0] = np.inf
        trial = x - (eta[idx] / norm)[:, None] * direction
        ll = score(trial, idx)
        better = -ll < f0
        swarm.move(idx[better], trial[better], ll[better])
        eta[idx[~better]] /= 2
        swarm.evaluations += 4 * len(idx)
        left -= 4 * len(idx)
    return swarm


def aco_weights(k: int, q: float) -> np.ndarray:
    """ACO_R rank weights ``omega_l = exp(-(l-1)² / (2 q² k²)) / (q k sqrt(2 pi))``, l = 1..k
    (Socha & Dorigo, EJOR 185, 2008, Eq. 9), normalised to probabilities (Eq. 10)."""
    rank = np.arange(k)
    omega = np.exp(-rank**2 / (2 * q * q * k * k)) / (q * k * np.sqrt(2 * np.pi))
    return omega / omega.sum()


def aco_sample(poses: np.ndarray, log_weights: np.ndarray, n_ants: int, q: float, xi: float,
               rng: np.random.Generator) -> tuple[np.ndarray, np.ndarray]:
    """Draw ants from ACO_R's Gaussian kernel over an archive of poses (Socha & Dorigo 2008).

    The archive is ranked by ``log_weights`` (best first). Each ant picks a guide ``l`` with
    probability :func:`aco_weights` of its rank, then samples each coordinate from
    ``N(s_l^i, sigma_l^i)``, ``sigma_l^i = xi sum_e |s_e^i - s_l^i| / (k - 1)`` (Eq. 11;
    heading differences wrapped).

    Returns
    -------
    ants : ndarray, shape (n_ants, 3)
    guides : ndarray of int, shape (n_ants,)
        Archive index of each ant's guide.
    """
    k = len(poses)
    order = np.argsort(-log_weights, kind="stable")
    ranks = order[rng.choice(k, size=n_ants, p=aco_weights(k, q))]
    spread = np.abs(pose_difference(poses[None, :, :], poses[:, None, :])).sum(axis=1)
    sigma = xi * spread / max(k - 1, 1)
    ants = poses[ranks] + sigma[ranks] * rng.standard_normal((n_ants, 3))
    ants[:, 2] = se2.wrap_angle(ants[:, 2])
    return ants, ranks


def ant_colony(swarm: Swarm, score: Score, rng: np.random.Generator, budget: int,
               q: float = 0.1, xi: float = 0.85) -> Swarm:
    """ACO_R over the particle poses, ``N - 1`` ants per iteration until ``budget`` is spent.

    A particle's map goes with its pose, so an ant is scored against its guide's map, and the
    archive update (Socha & Dorigo: keep the k best of archive and ants) is done per map: a
    particle takes the pose of its best ant when that ant's re-weighted log weight is higher.
    """
    n = len(swarm.poses)
    left = budget
    while left > 0 and n > 1:
        ants, guides = aco_sample(swarm.poses, swarm.log_weights, min(n - 1, left), q, xi, rng)
        ll = score(ants, guides)
        swarm.evaluations += len(ants)
        left -= len(ants)
        gain = ll - swarm.log_likelihood[guides]
        for g in np.unique(guides):
            mine = np.flatnonzero(guides == g)
            top = mine[np.argmax(gain[mine])]
            if gain[top] > 0:
                swarm.move(np.array([g]), ants[top:top + 1], ll[top:top + 1])
    return swarm
