"""numba kernels of the two searches: all candidates of one step (or one GA generation) at once.

They compute exactly what the reference definitions compute one candidate at a time
(:func:`~.local_search.eq1_score`, :func:`~.local_search.eq2_score` and
:func:`~.backend.window_objectives_reference`; tests compare them) but without a Python
call per candidate or per scan. Cell keys follow :func:`~.local_search.cell_keys`:
``(floor(y * (1 / res)) << 32) + floor(x * (1 / res))``.
"""

from __future__ import annotations

import numba
import numpy as np


@numba.njit(cache=True, inline="always")
def _key(x: float, y: float, inv_res: float) -> np.int64:
    return (np.int64(np.floor(y * inv_res)) << np.int64(32)) + np.int64(np.floor(x * inv_res))


@numba.njit(cache=True)
def _contains(sorted_keys: np.ndarray, key: np.int64) -> bool:
    """Binary search of ``key`` in the sorted int64 array."""
    lo, hi = 0, len(sorted_keys)
    while lo < hi:
        mid = (lo + hi) >> 1
        if sorted_keys[mid] < key:
            lo = mid + 1
        else:
            hi = mid
    return lo < len(sorted_keys) and sorted_keys[lo] == key


@numba.njit(cache=True)
def _new_distinct(keys: np.ndarray, fixed: np.ndarray) -> int:
    """Distinct values of ``keys`` (sorted in place) that are not in ``fixed``."""
    keys.sort()
    new = 0
    for i in range(len(keys)):
        if (i == 0 or keys[i] != keys[i - 1]) and not _contains(fixed, keys[i]):
            new += 1
    return new


@numba.njit(cache=True)
def local_cells(poses: np.ndarray, hits: np.ndarray, map_keys: np.ndarray,
                map_rows: np.ndarray, map_cols: np.ndarray, map_counts: np.ndarray,
                inv_res: float, scan_window: bool):
    """Map-part cells, their observations and the scan's new cells, per candidate pose.

    Parameters
    ----------
    poses : ndarray, shape (P, 3)
        Candidate poses of the scan.
    hits : ndarray, shape (K, 2)
        The scan's beam hits, robot frame, metres.
    map_keys, map_rows, map_cols, map_counts : ndarray, shape (C,)
        Sorted occupied keys of the map part, their lattice rows and columns, observations.
    inv_res : float
        ``1 / resolution``, 1/m.
    scan_window : bool
        Count only the map cells inside the bounding box of the candidate scan's cells.

    Returns
    -------
    cells, observations, new : ndarray of int64, shape (P,)
        Occupied cells of the (windowed) map part, their observation count, and the distinct
        scan cells not among them.
    """
    n, k = poses.shape[0], hits.shape[0]
    cells = np.empty(n, np.int64)
    obs = np.empty(n, np.int64)
    new = np.empty(n, np.int64)
    keys = np.empty(k, np.int64)
    for p in range(n):
        c, s = np.cos(poses[p, 2]), np.sin(poses[p, 2])
        rmin, rmax, cmin, cmax = np.int64(2**62), -np.int64(2**62), np.int64(2**62), -np.int64(2**62)
        for i in range(k):
            x = poses[p, 0] + c * hits[i, 0] - s * hits[i, 1]
            y = poses[p, 1] + s * hits[i, 0] + c * hits[i, 1]
            r, q = np.int64(np.floor(y * inv_res)), np.int64(np.floor(x * inv_res))
            keys[i] = (r << np.int64(32)) + q
            rmin, rmax, cmin, cmax = min(rmin, r), max(rmax, r), min(cmin, q), max(cmax, q)
        if scan_window and k > 0:
            sub_n = 0
            for j in range(len(map_keys)):
                if rmin <= map_rows[j] <= rmax and cmin <= map_cols[j] <= cmax:
                    sub_n += 1
            sub = np.empty(sub_n, np.int64)
            total, m = 0, 0
            for j in range(len(map_keys)):
                if rmin <= map_rows[j] <= rmax and cmin <= map_cols[j] <= cmax:
                    sub[m] = map_keys[j]
                    total += map_counts[j]
                    m += 1
            cells[p], obs[p] = sub_n, total
            new[p] = _new_distinct(keys, sub)
        else:
            cells[p], obs[p] = len(map_keys), map_counts.sum()
            new[p] = _new_distinct(keys, map_keys)
    return cells, obs, new


@numba.njit(cache=True, parallel=True)
def window_cells(poses: np.ndarray, hits: np.ndarray, owner: np.ndarray, fixed: np.ndarray,
                 fixed_in_box: np.ndarray, box: np.ndarray, inv_res: float):
    """New obstacle cells and path conflicts of candidate trajectories of a window.

    Cells inside ``box`` are tracked in a dense per-candidate mask (no sort); the few keys
    that fall outside it are sorted and looked up in ``fixed``. The counts do not depend on
    the box, only the speed does.

    Parameters
    ----------
    poses : ndarray, shape (P, S, 3)
        Candidate poses of the window's ``S`` steps.
    hits : ndarray, shape (T, 2)
        Beam hits of all ``S`` steps, robot frames, metres, concatenated.
    owner : ndarray of int64, shape (T,)
        Step (``0 .. S - 1``) of each hit.
    fixed : ndarray of int64, shape (F,)
        Sorted obstacle keys of the steps before the window.
    fixed_in_box : ndarray of uint8, shape (H * W,)
        1 where a cell of the box (row-major) is among ``fixed``.
    box : ndarray of int64, shape (4,)
        ``(row0, col0, H, W)``: lattice row and column of the box's first cell, and its size.
    inv_res : float
        ``1 / resolution``, 1/m.

    Returns
    -------
    new : ndarray of int64, shape (P,)
        Distinct cells of the window's hits not among ``fixed``.
    conflicts : ndarray of int64, shape (P,)
        Distinct cells of the window's path that hold an obstacle (fixed or the window's).
    """
    n, t, steps = poses.shape[0], hits.shape[0], poses.shape[1]
    row0, col0, height, width = box[0], box[1], box[2], box[3]
    new = np.empty(n, np.int64)
    conflicts = np.empty(n, np.int64)
    for p in numba.prange(n):
        seen = np.zeros(height * width, np.uint8)
        outside = np.empty(t, np.int64)
        n_out, count = 0, 0
        for i in range(t):
            pose = poses[p, owner[i]]
            c, s = np.cos(pose[2]), np.sin(pose[2])
            x = pose[0] + c * hits[i, 0] - s * hits[i, 1]
            y = pose[1] + s * hits[i, 0] + c * hits[i, 1]
            r, q = np.int64(np.floor(y * inv_res)) - row0, np.int64(np.floor(x * inv_res)) - col0
            if 0 <= r < height and 0 <= q < width:
                idx = r * width + q
                if seen[idx] == 0:
                    seen[idx] = 1
                    if fixed_in_box[idx] == 0:
                        count += 1
            else:
                outside[n_out] = _key(x, y, inv_res)
                n_out += 1
        out = outside[:n_out]
        new[p] = count + _new_distinct(out, fixed)  # leaves out sorted
        path = np.empty(steps, np.int64)
        for j in range(steps):
            path[j] = _key(poses[p, j, 0], poses[p, j, 1], inv_res)
        path.sort()
        hit = 0
        for j in range(steps):
            if j > 0 and path[j] == path[j - 1]:
                continue
            r = (path[j] + (np.int64(1) << np.int64(31))) >> np.int64(32)
            q = path[j] - (r << np.int64(32))
            r, q = r - row0, q - col0
            if 0 <= r < height and 0 <= q < width:
                idx = r * width + q
                if seen[idx] == 1 or fixed_in_box[idx] == 1:
                    hit += 1
            elif _contains(fixed, path[j]) or _contains(out, path[j]):
                hit += 1
        conflicts[p] = hit
    return new, conflicts
