"""Correlative scan matching with multi-resolution branch and bound (Olson, ICRA 2009).

The search is exhaustive over a lattice around the guess: translations in steps of one fine
cell, ``guess + (i, j) * resolution`` for ``|i|, |j| <= n``, and headings
``guess_theta + k * theta_step`` for ``|k| <= K``. The query is rotated once per heading;
a translation is then an integer shift of the query's cells.

Multi-resolution (Olson, section IV): the translations are split into blocks of
``f x f`` (``f = coarse_factor``). A block's score on the bound grid
(:meth:`LikelihoodGrid.coarsened`) is at least the fine score of every translation in it.
Blocks are visited best bound first, and a block is evaluated on the fine grid only while its
bound can still beat the best fine score found (branch and bound). The search goes on a
little past that point, to blocks whose bound is within :data:`COVARIANCE_CUTOFF` in
likelihood of the best, so that the covariance (Olson, eqs. 14-16) sees every candidate whose
weight is not negligible.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numba
import numpy as np

from toolkit import se2
from toolkit.scanmatch.config import ScanMatchConfig
from toolkit.scanmatch.likelihood import LikelihoodGrid
from toolkit.scanmatch.result import MatchResult, failed, usable_hits

#: Candidates whose likelihood is below this fraction of the best one's are left out of the
#: covariance (and so need not be evaluated).
COVARIANCE_CUTOFF = 1e-3


@dataclass(frozen=True)
class SearchWindow:
    """The candidate lattice of one search.

    Attributes
    ----------
    thetas : ndarray, shape (T,)
        Candidate headings, radians (``guess_theta + k * theta_step``, not wrapped).
    theta_step : float
        Radians.
    n_xy : int
        Translations are ``guess + (i, j) * resolution`` for ``-n_xy <= i, j <= n_xy``.
    resolution : float
        Metres.
    """

    thetas: np.ndarray
    theta_step: float
    n_xy: int
    resolution: float

    def poses(self, guess: np.ndarray) -> np.ndarray:
        """Every candidate pose, shape (T, 2 n + 1, 2 n + 1, 3), indexed ``[k, i, j]``."""
        steps = np.arange(-self.n_xy, self.n_xy + 1) * self.resolution
        t, i, j = np.meshgrid(self.thetas, steps, steps, indexing="ij")
        return np.stack([guess[0] + i, guess[1] + j, t], axis=-1)


def search_window(query: np.ndarray, guess: np.ndarray, config: ScanMatchConfig) -> SearchWindow:
    """The candidate lattice for ``query`` (M, 2) around ``guess`` (3,).

    The heading step is ``config.theta_step``, or ``resolution / r_max`` for ``r_max`` the
    longest query range, so that the farthest point moves about one cell per step (Olson);
    it is then shrunk so that the steps tile ``[-window_theta, window_theta]`` exactly.
    """
    step = config.theta_step
    if step is None:
        reach = float(np.hypot(query[:, 0], query[:, 1]).max()) if len(query) else 0.0
        step = config.resolution / max(reach, config.resolution)
    n_theta = int(math.ceil(config.window_theta / step - 1e-9))
    if n_theta > 0:
        step = config.window_theta / n_theta
    thetas = float(guess[2]) + step * np.arange(-n_theta, n_theta + 1)
    n_xy = int(math.ceil(config.window_xy / config.resolution - 1e-9))
    return SearchWindow(thetas, float(step), n_xy, config.resolution)


def correlative_match(grid_fine: LikelihoodGrid, grid_coarse: LikelihoodGrid, query: np.ndarray,
                      guess: np.ndarray, config: ScanMatchConfig = ScanMatchConfig()
                      ) -> MatchResult:
    """Best lattice pose of ``query`` on ``grid_fine``, by branch and bound (Olson 2009).

    Parameters
    ----------
    grid_fine : LikelihoodGrid
        Likelihood field of the reference points (:meth:`LikelihoodGrid.from_points`).
    grid_coarse : LikelihoodGrid
        ``grid_fine.coarsened(f)``; its ``span`` sets the block size.
    query : ndarray, shape (M, 2)
        Hit points in the query robot frame, metres; those beyond ``config.max_range`` and
        non-finite ones are dropped.
    guess : ndarray, shape (3,)
        Centre of the search window: the initial relative pose.
    config : ScanMatchConfig

    Returns
    -------
    MatchResult
        The best candidate's pose and fine score, and the likelihood-weighted covariance of
        the evaluated candidates; ``ok=False`` (pose = guess) with fewer than
        ``config.min_points`` usable hits or no overlap at all.
    """
    guess = np.asarray(guess, dtype=float).reshape(3)
    if grid_coarse.resolution != grid_fine.resolution or grid_fine.span != 1:
        raise ValueError("grid_coarse must be grid_fine.coarsened(factor)")
    q = usable_hits(query, config.max_range)
    if len(q) < config.min_points:
        return failed(guess, config)
    window = search_window(q, guess, config)
    scores = search(grid_fine, grid_coarse, q, guess, window)
    best = float(scores.max())
    if not best > 0.0:
        return failed(guess, config)
    k, i, j = np.unravel_index(int(np.argmax(scores)), scores.shape)
    offset = np.array([(i - window.n_xy) * window.resolution,
                       (j - window.n_xy) * window.resolution, window.thetas[k] - guess[2]])
    pose = guess + offset
    pose[2] = se2.wrap_angle(pose[2])
    return MatchResult(pose, candidate_covariance(scores, window, len(q)), best, True, 0)


def search(grid_fine: LikelihoodGrid, grid_coarse: LikelihoodGrid, query: np.ndarray,
           guess: np.ndarray, window: SearchWindow, exhaustive: bool = False) -> np.ndarray:
    """Fine scores of the lattice candidates that branch and bound evaluated.

    Parameters
    ----------
    grid_fine, grid_coarse : LikelihoodGrid
    query : ndarray, shape (M, 2)
        Usable hits, M >= 1.
    guess : ndarray, shape (3,)
    window : SearchWindow
    exhaustive : bool
        Evaluate every candidate (no pruning), for tests and comparisons.

    Returns
    -------
    ndarray, shape (T, 2 n + 1, 2 n + 1)
        Fine score of candidate ``[k, i, j]`` (see :meth:`SearchWindow.poses`), -1 where it
        was pruned (never with ``exhaustive``).
    """
    f = grid_coarse.span
    rows, cols = _lattice_cells(np.ascontiguousarray(query), guess[0], guess[1], window.thetas,
                                1.0 / window.resolution)
    fine_r0, fine_c0 = grid_fine.spec.offset
    coarse_r0, coarse_c0 = grid_coarse.spec.offset
    starts = np.arange(0, 2 * window.n_xy + 1, f, dtype=np.int64) - window.n_xy
    bounds = _block_bounds(grid_coarse.values, rows - coarse_r0, cols - coarse_c0, starts)
    order = np.argsort(-bounds.ravel(), kind="stable")
    ratio = -1.0 if exhaustive else COVARIANCE_CUTOFF ** (1.0 / len(query))
    scores = np.full((len(window.thetas), 2 * window.n_xy + 1, 2 * window.n_xy + 1), -1.0)
    _branch_and_bound(grid_fine.values, rows - fine_r0, cols - fine_c0, window.n_xy, f,
                      order, bounds.ravel(), ratio, scores)
    return scores


def candidate_covariance(scores: np.ndarray, window: SearchWindow, n_points: int) -> np.ndarray:
    """Covariance (3, 3) of the candidates weighted by their likelihood (Olson, eqs. 14-16).

    A candidate's weight is ``(s / s_best) ** M``: its score ``s`` read as the geometric mean
    of ``M`` per-point likelihoods. A floor of ``step^2 / 12`` per axis (the lattice's own
    quantisation) keeps the result positive definite.
    """
    k, i, j = np.nonzero(scores > 0.0)
    s = scores[k, i, j]
    w = np.exp(n_points * (np.log(s) - np.log(s.max())))
    x = np.column_stack([(i - window.n_xy) * window.resolution,
                         (j - window.n_xy) * window.resolution,
                         window.thetas[k] - window.thetas[len(window.thetas) // 2]])
    mean = w @ x / w.sum()
    d = x - mean
    cov = (w[:, None] * d).T @ d / w.sum()
    floor = np.array([window.resolution, window.resolution, window.theta_step]) ** 2 / 12.0
    return 0.5 * (cov + cov.T) + np.diag(floor)


@numba.njit(cache=True)
def _lattice_cells(query, gx, gy, thetas, inv_res):
    """Lattice cells (T, M) of the query under ``(gx, gy, thetas[k])``, rows and cols.

    Same arithmetic as :func:`toolkit.se2.transform_points` then
    :func:`toolkit.grid.spec.lattice_index`.
    """
    rows = np.empty((thetas.shape[0], query.shape[0]), dtype=np.int64)
    cols = np.empty_like(rows)
    for t in range(thetas.shape[0]):
        c, s = np.cos(thetas[t]), np.sin(thetas[t])
        for k in range(query.shape[0]):
            cols[t, k] = np.int64(np.floor((gx + c * query[k, 0] - s * query[k, 1]) * inv_res))
            rows[t, k] = np.int64(np.floor((gy + s * query[k, 0] + c * query[k, 1]) * inv_res))
    return rows, cols


@numba.njit(cache=True, inline="always")
def _shifted_mean(values, rows, cols, t, di, dj):
    """Mean of ``values`` at cells ``(rows[t] + dj, cols[t] + di)``; outside counts 0."""
    height, width = values.shape
    acc = 0.0
    for k in range(rows.shape[1]):
        r = rows[t, k] + dj
        c = cols[t, k] + di
        if 0 <= r < height and 0 <= c < width:
            acc += values[r, c]
    return acc / rows.shape[1]


@numba.njit(cache=True)
def _block_bounds(bound_values, rows, cols, starts):
    """Bound of every block, (T, B, B): the bound grid's mean at the block's first shift."""
    n_blocks = starts.shape[0]
    out = np.empty((rows.shape[0], n_blocks, n_blocks))
    for t in range(rows.shape[0]):
        for a in range(n_blocks):
            for b in range(n_blocks):
                out[t, a, b] = _shifted_mean(bound_values, rows, cols, t, starts[a], starts[b])
    return out


@numba.njit(cache=True)
def _branch_and_bound(values, rows, cols, n, f, order, bounds, ratio, scores):
    """Evaluate blocks in ``order`` (best bound first) into ``scores`` (T, 2n+1, 2n+1) while
    a block's bound is at least ``ratio`` times the best fine score so far (all blocks for
    ``ratio < 0``; blocks with a zero bound are skipped otherwise)."""
    n_blocks = (2 * n + f) // f
    best = 0.0
    for idx in order:
        if bounds[idx] < best * ratio or (bounds[idx] <= 0.0 and ratio >= 0.0):
            break
        t = idx // (n_blocks * n_blocks)
        a = (idx // n_blocks) % n_blocks
        b = idx % n_blocks
        for i in range(a * f, min(a * f + f, 2 * n + 1)):
            for j in range(b * f, min(b * f + f, 2 * n + 1)):
                s = _shifted_mean(values, rows, cols, t, i - n, j - n)
                scores[t, i, j] = s
                best = max(best, s)
    return best
