"""Local search of section 3.1: PSO over the error of the last step's odometry.

A particle ``p = (dx, dy, dtheta)`` is the error of one odometry increment; it lives in the
cube ``[-max] .. [+max]`` per axis. Velocity and position follow Eq. 3-4; a candidate is scored
by inserting the step's scan into the current map part and evaluating Eq. 1 (minus the
occupied cells) or Eq. 2 (mean observations per occupied cell). Both read obstacle cells only,
so one evaluation costs Theta(k) for k beam hits and a step Theta(k m n).
"""

from __future__ import annotations

import numpy as np

from backends.pso_ga import kernels
from toolkit import se2
from toolkit.grid.spec import lattice_index


def cell_keys(points: np.ndarray, resolution: float) -> np.ndarray:
    """Lattice keys of world points, the convention of :mod:`toolkit.grid.spec`.

    Parameters
    ----------
    points : ndarray, shape (..., 2)
        ``(x, y)``, metres.
    resolution : float
        Cell side, metres.

    Returns
    -------
    ndarray of int64, shape (...)
        ``row * 2**32 + col`` with ``row = floor(y / res)``, ``col = floor(x / res)``.
    """
    rows = lattice_index(points[..., 1], resolution)
    cols = lattice_index(points[..., 0], resolution)
    return (rows << np.int64(32)) + cols


def eq1_score(map_keys: np.ndarray, map_counts: np.ndarray, scan_keys: np.ndarray) -> float:
    """Eq. 1: minus the number of occupied cells of the map part with the scan inserted.

    Parameters
    ----------
    map_keys : ndarray of int64, shape (C,)
        Sorted keys of the occupied cells of the map part.
    map_counts : ndarray, shape (C,)
        Observations of each of those cells (all > 0).
    scan_keys : ndarray of int64, shape (K,)
        Cell keys of the scan's hits at the candidate pose.
    """
    return -float(len(map_keys) + _new_cells(map_keys, scan_keys))


def eq2_score(map_keys: np.ndarray, map_counts: np.ndarray, scan_keys: np.ndarray) -> float:
    """Eq. 2: observations over occupied cells of the map part with the scan inserted."""
    cells = len(map_keys) + _new_cells(map_keys, scan_keys)
    if cells == 0:
        return 0.0
    return float(map_counts.sum() + len(scan_keys)) / cells


def _new_cells(map_keys: np.ndarray, scan_keys: np.ndarray) -> int:
    """Distinct cells of ``scan_keys`` not in the sorted ``map_keys``."""
    unique = np.unique(scan_keys)
    if len(map_keys) == 0:
        return len(unique)
    pos = np.clip(np.searchsorted(map_keys, unique), 0, len(map_keys) - 1)
    return int(np.count_nonzero(map_keys[pos] != unique))


def pso_update(p: np.ndarray, v: np.ndarray, pbest: np.ndarray, gbest: np.ndarray,
               rng: np.random.Generator, w: float, c1: float = 2.0,
               c2: float = 2.0) -> tuple[np.ndarray, np.ndarray]:
    """One step of Eq. 3-4 for every particle.

    ``v <- w v + c1 r1 (pbest - p) + c2 r2 (gbest - p)``, ``p <- p + v``, with ``r1, r2``
    uniform in [0, 1] per particle and coordinate.

    Parameters
    ----------
    p, v, pbest : ndarray, shape (m, D)
        Positions, velocities and personal bests.
    gbest : ndarray, shape (D,)
        Best position of the swarm.

    Returns
    -------
    new positions (m, D), new velocities (m, D)
    """
    r1 = rng.random(p.shape)
    r2 = rng.random(p.shape)
    v_new = w * v + c1 * r1 * (pbest - p) + c2 * r2 * (gbest[None, :] - p)
    return p + v_new, v_new


def pso_search(score, bounds: np.ndarray, rng: np.random.Generator, *, particles: int,
                       iterations: int, w: float, c1: float, c2: float,
                       zero_particle: bool = True) -> tuple[np.ndarray, float]:
    """Maximise ``score(p)`` over the cube ``|p| <= bounds`` by PSO (Eq. 3-4).

    Positions leaving the cube are clipped back to it and their velocity along that axis
    zeroed (the paper does not say; this keeps the search in its cube).

    Parameters
    ----------
    score : callable
        ``score(p (P, D)) -> (P,)``: the scores of ``P`` positions at once, higher is better.
    bounds : ndarray, shape (D,)
        Half-widths of the cube.

    Returns
    -------
    best position (D,), its score
    """
    p = rng.uniform(-bounds, bounds, size=(particles, len(bounds)))
    if zero_particle:
        p[0] = 0.0
    v = np.zeros_like(p)
    f = score(p)
    pbest, pbest_f = p.copy(), f.copy()
    g = int(np.argmax(f))
    for _ in range(iterations):
        p, v = pso_update(p, v, pbest, pbest[g], rng, w, c1, c2)
        out = np.abs(p) > bounds
        p = np.clip(p, -bounds, bounds)
        v[out] = 0.0
        f = score(p)
        better = f > pbest_f
        pbest[better], pbest_f[better] = p[better], f[better]
        g = int(np.argmax(pbest_f))
    return pbest[g].copy(), float(pbest_f[g])


def split_keys(keys: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Lattice ``(rows, cols)`` of :func:`cell_keys` keys (columns may be negative)."""
    rows = (keys + (np.int64(1) << np.int64(31))) >> np.int64(32)
    return rows, keys - (rows << np.int64(32))


def step_score(kind: str, prev_pose: np.ndarray, increment: np.ndarray, hits_local: np.ndarray,
               map_keys: np.ndarray, map_counts: np.ndarray, resolution: float,
               scan_window: bool = False):
    """The score of corrections ``p`` of ``increment``: the scan at ``prev ⊕ (u + p)``.

    Scores every candidate of a PSO iteration in one :func:`~.kernels.local_cells` call;
    the values equal :func:`eq1_score` / :func:`eq2_score` of each candidate's cell keys.

    Parameters
    ----------
    kind : {"eq1", "eq2"}
    prev_pose : ndarray, shape (3,)
    increment : ndarray, shape (3,)
        Measured odometry of the step, in the frame of ``prev_pose``.
    hits_local : ndarray, shape (K, 2)
        The step's beam hits in the robot frame, metres.
    map_keys, map_counts : ndarray, shape (C,)
        Sorted occupied cells of the map part and their observations.
    scan_window : bool
        Restrict the map part to the ``m_t x n_t`` bounding box of the candidate scan's
        cells (then Eq. 2 is no longer a monotone function of Eq. 1, see the config).

    Returns
    -------
    callable ``score(p (P, 3)) -> (P,)``
    """
    rows, cols = split_keys(map_keys)
    hits = np.ascontiguousarray(hits_local, dtype=float)
    counts = np.asarray(map_counts, dtype=np.int64)

    def score(p: np.ndarray) -> np.ndarray:
        poses = se2.compose(prev_pose[None, :], increment[None, :] + p)
        cells, obs, new = kernels.local_cells(poses, hits, map_keys, rows, cols, counts,
                                              1.0 / resolution, scan_window)
        if kind == "eq1":
            return -(cells + new).astype(float)
        total = cells + new
        return np.where(total > 0, (obs + len(hits)) / np.maximum(total, 1), 0.0)

    return score
