"""Content-addressed cache of prefix count grids and whole-trajectory results.

A GA population keeps many identical trajectory prefixes once it converges (a child equals
its parents up to the first changed gene) and many identical strings. The count grid of the
first ``k`` scans depends only on the first ``k`` poses, so the :class:`FitnessEvaluator
<toolkit.grid.fitness.FitnessEvaluator>` checkpoints it at fixed scans ``k = C, 2C, ...``
and keys it by a chained 128-bit hash of those poses' bits. Every hit is verified
against a stored copy of the poses (``np.array_equal``), so a result never depends on what
the cache holds. Entries are evicted least-recently-used under one byte budget.
"""

from __future__ import annotations

from collections import OrderedDict
from dataclasses import dataclass
from typing import Hashable

import numba
import numpy as np


@dataclass(eq=False)
class Checkpoint:
    """Count grid of the first ``scan`` scans of a trajectory, cropped to its touched box.

    Attributes
    ----------
    scan : int
        Scans ``0 .. scan - 1`` are counted.
    poses : ndarray, shape (scan, 3)
        The prefix it was built from (verification copy).
    box : ndarray of int64, shape (8,)
        Touched ``rmin, rmax, cmin, cmax`` then hit box, in *lattice* rows and columns, so a
        checkpoint stays valid when the evaluator's grid grows.
    emp, occ : ndarray of int32, shape (rmax - rmin + 1, cmax - cmin + 1)
        Counts over the touched box.
    """

    scan: int
    poses: np.ndarray
    box: np.ndarray
    emp: np.ndarray
    occ: np.ndarray

    @property
    def nbytes(self) -> int:
        return self.poses.nbytes + self.emp.nbytes + self.occ.nbytes + 64


@dataclass(eq=False)
class CachedResult:
    """``(MC1, MC2, n_occupied)`` of one whole trajectory."""

    poses: np.ndarray
    row: np.ndarray

    @property
    def nbytes(self) -> int:
        return self.poses.nbytes + 64


class LruCache:
    """Least-recently-used store of :class:`Checkpoint` / :class:`CachedResult` by bytes."""

    def __init__(self, max_bytes: int):
        self.max_bytes = int(max_bytes)
        self.nbytes = 0
        self._entries: OrderedDict[Hashable, Checkpoint | CachedResult] = OrderedDict()
        self.hits = 0
        self.misses = 0

    def __len__(self) -> int:
        return len(self._entries)

    def __contains__(self, key: Hashable) -> bool:
        return key in self._entries

    def get(self, key: Hashable, poses: np.ndarray):
        """The entry under ``key`` if its stored poses equal the same-length prefix of
        ``poses`` exactly, else None."""
        entry = self._entries.get(key)
        if entry is None or not np.array_equal(entry.poses, poses[: len(entry.poses)]):
            self.misses += 1
            return None
        self._entries.move_to_end(key)
        self.hits += 1
        return entry

    def put(self, key: Hashable, entry: Checkpoint | CachedResult) -> None:
        """Store ``entry`` (if it fits the budget at all), evicting the oldest entries."""
        if entry.nbytes > self.max_bytes:
            return
        old = self._entries.pop(key, None)
        if old is not None:
            self.nbytes -= old.nbytes
        self._entries[key] = entry
        self.nbytes += entry.nbytes
        while self.nbytes > self.max_bytes:
            _, dropped = self._entries.popitem(last=False)
            self.nbytes -= dropped.nbytes


def checkpoint_scans(n_scans: int, every: int) -> np.ndarray:
    """Checkpoint scans ``every, 2 every, ...`` strictly below ``n_scans``, int64."""
    return np.arange(every, n_scans, every, dtype=np.int64)


@numba.njit(cache=True)
def _chained_hashes(bits, bounds):  # pragma: no cover (jit)
    """Two 64-bit multiply-xorshift hashes of every prefix ``bits[p, :3 * bounds[j]]``."""
    n_cand, n_bounds = bits.shape[0], bounds.shape[0]
    out = np.empty((n_cand, n_bounds, 2), np.uint64)
    m1, m2 = np.uint64(0x9E3779B97F4A7C15), np.uint64(0xC2B2AE3D27D4EB4F)
    s29, s31 = np.uint64(29), np.uint64(31)
    for p in range(n_cand):
        h1, h2 = np.uint64(0x243F6A8885A308D3), np.uint64(0x13198A2E03707344)
        lo = 0
        for j in range(n_bounds):
            for i in range(3 * lo, 3 * bounds[j]):
                v = bits[p, i]
                h1 = (h1 ^ v) * m1
                h1 ^= h1 >> s29
                h2 = (h2 + v) * m2
                h2 ^= h2 >> s31
            out[p, j, 0], out[p, j, 1] = h1, h2
            lo = bounds[j]
    return out


def prefix_digests(poses: np.ndarray, scans: np.ndarray) -> tuple[list[list[bytes]], list[bytes]]:
    """Chained 128-bit digests of every candidate's prefixes (not cryptographic: every use
    is verified exactly).

    Parameters
    ----------
    poses : ndarray, shape (P, N, 3), C-contiguous float64
    scans : ndarray of int, shape (J,)
        Checkpoint scans.

    Returns
    -------
    prefix : list of P lists of J bytes
        ``prefix[p][j]`` identifies ``poses[p, :scans[j]]``.
    full : list of P bytes
        Identifies the whole of ``poses[p]``.
    """
    bounds = np.append(np.asarray(scans, np.int64), poses.shape[1])
    bits = np.ascontiguousarray(poses).reshape(len(poses), -1).view(np.uint64)
    hashes = _chained_hashes(bits, bounds)
    prefix = [[row.tobytes() for row in cand[:-1]] for cand in hashes]
    return prefix, [cand[-1].tobytes() for cand in hashes]
