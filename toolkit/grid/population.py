"""Parallel numba kernels over a population of candidate trajectories.

Each thread owns one pair of flat count grids (``emp_t[t]``, ``occ_t[t]``, int32, H * W) and
a list of candidates fixed in advance by :func:`balance` from the scans each must trace
(``numba.get_thread_id`` with dynamic chunks would also balance under outside load, but a
kernel using it cannot be cached on disk).

numba's on-disk cache keys a kernel by its own file only: after editing
:mod:`toolkit.grid.raycast`, also touch this file (or delete ``__pycache__``), or these
kernels keep the old inlined code.

A candidate may start from a *base*: a checkpointed count
grid of the first ``k`` scans of its trajectory, stored as the crop of its touched box
(``base_emp`` / ``base_occ`` concatenated, ``base_meta[q] = (offset, box[0..7])`` in grid
coordinates). After tracing, one pass over the touched box sums ``min(occ, emp)``, counts the
occupied cells and zeroes the grid for the next candidate.
"""

from __future__ import annotations

import numba
import numpy as np

from toolkit.grid.raycast import box_area, reduce_and_clear, reset_box, trace_scans

#: Columns of the integer result array of :func:`evaluate_population`.
MC1, MC2, N_OCCUPIED = 0, 1, 2


@numba.njit(cache=True, boundscheck=False)
def paste_base(emp, occ, width, base_emp, base_occ, meta, box):  # pragma: no cover (jit)
    """Copy one base crop into the flat grids and set ``box`` to its boxes."""
    offset = meta[0]
    r_lo, r_hi, c_lo, c_hi = meta[1], meta[2], meta[3], meta[4]
    w = c_hi - c_lo + 1
    for r in range(r_lo, r_hi + 1):
        src = offset + (r - r_lo) * w
        dst = r * width + c_lo
        for i in range(w):
            emp[dst + i] = base_emp[src + i]
            occ[dst + i] = base_occ[src + i]
    for i in range(8):
        box[i] = meta[1 + i]


def balance(work: np.ndarray, n_threads: int) -> tuple[np.ndarray, np.ndarray]:
    """Candidates per thread, longest first to the least loaded (LPT scheduling).

    Parameters
    ----------
    work : ndarray, shape (P,)
        Scans to trace per candidate (0: nothing to do).
    n_threads : int

    Returns
    -------
    order : ndarray of int64, shape (P,)
        Candidates grouped by thread.
    bounds : ndarray of int64, shape (n_threads + 1,)
        Thread ``t`` takes ``order[bounds[t]:bounds[t + 1]]``.
    """
    load = np.zeros(n_threads)
    owner = np.zeros(len(work), np.int64)
    for p in np.argsort(-np.asarray(work), kind="stable"):
        owner[p] = int(np.argmin(load))
        load[owner[p]] += work[p]
    order = np.argsort(owner, kind="stable").astype(np.int64)
    bounds = np.searchsorted(owner[order], np.arange(n_threads + 1)).astype(np.int64)
    return order, bounds


@numba.njit(cache=True, parallel=True)
def evaluate_population(poses, lx, ly, hit, inv, row0, col0, width, recip, start_scan,
                        start_base, base_emp, base_occ, base_meta, order, bounds, emp_t, occ_t,
                        out):  # pragma: no cover (jit)
    """Fill ``out[p] = (MC1, MC2, n_occupied)`` for every candidate with ``start_scan >= 0``.

    ``poses`` (P, N, 3); candidate ``p`` starts from base ``start_base[p]`` (-1: empty grid)
    holding its first ``start_scan[p]`` scans. Thread ``t`` takes the candidates
    ``order[bounds[t]:bounds[t + 1]]`` (:func:`balance`).
    """
    n_scans = poses.shape[1]
    for t in numba.prange(emp_t.shape[0]):
        emp = emp_t[t]
        occ = occ_t[t]
        box = np.empty(8, np.int64)
        for i in range(bounds[t], bounds[t + 1]):
            p = order[i]
            if start_scan[p] < 0:
                continue
            reset_box(box)
            if start_base[p] >= 0:
                paste_base(emp, occ, width, base_emp, base_occ, base_meta[start_base[p]], box)
            trace_scans(poses[p], lx, ly, hit, inv, row0, col0, width, recip, start_scan[p],
                        n_scans, emp, occ, box)
            mc1, n_occ = reduce_and_clear(emp, occ, width, box)
            out[p, MC1] = mc1
            out[p, MC2] = box_area(box)
            out[p, N_OCCUPIED] = n_occ


@numba.njit(cache=True, parallel=True)
def build_checkpoints(poses, lx, ly, hit, inv, row0, col0, width, recip, task_base, task_from,
                      task_snaps, snap_scan, snap_cand, base_emp, base_occ, base_meta, emp_t,
                      occ_t, snap_emp, snap_occ, snap_box):  # pragma: no cover (jit)
    """Checkpoint grids by chains of snapshots.

    Task ``i`` starts from base ``task_base[i]`` (-1: empty grid) at scan ``task_from[i]``;
    for ``m`` in ``task_snaps[i] .. task_snaps[i + 1] - 1`` (increasing scans) it traces
    candidate ``snap_cand[m]`` up to scan ``snap_scan[m]`` (exclusive) and copies the grid's
    touched box into ``snap_emp[m]`` / ``snap_occ[m]`` (full size, zeroed) and its boxes
    into ``snap_box[m]``.
    """
    n_threads = emp_t.shape[0]
    n_tasks = task_base.shape[0]
    for t in numba.prange(n_threads):
        emp = emp_t[t]
        occ = occ_t[t]
        box = np.empty(8, np.int64)
        for i in range(t, n_tasks, n_threads):
            reset_box(box)
            if task_base[i] >= 0:
                paste_base(emp, occ, width, base_emp, base_occ, base_meta[task_base[i]], box)
            k = task_from[i]
            for m in range(task_snaps[i], task_snaps[i + 1]):
                trace_scans(poses[snap_cand[m]], lx, ly, hit, inv, row0, col0, width, recip, k,
                            snap_scan[m], emp, occ, box)
                k = snap_scan[m]
                for r in range(box[0], box[1] + 1):
                    for cc in range(r * width + box[2], r * width + box[3] + 1):
                        snap_emp[m, cc] = emp[cc]
                        snap_occ[m, cc] = occ[cc]
                snap_box[m, :] = box
            reduce_and_clear(emp, occ, width, box)
