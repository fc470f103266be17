"""The fast fitness path: :class:`FitnessEvaluator` over whole populations of trajectories.

One call of :meth:`FitnessEvaluator.evaluate` runs one parallel numba kernel over the
candidates (:func:`toolkit.grid.population.evaluate_population`, per-thread grids sized in
advance from all candidates' bounds). With caching on (the default), it first

1. answers candidates identical to one already scored (in this call or a cached earlier
   one) without tracing;
2. starts each remaining candidate from the deepest cached checkpoint of its prefix, or from
   a checkpoint shared by at least two candidates of this call, built once
   (:mod:`toolkit.grid.planner`);

where the previous call's best candidate counts as a member that shares (a GA's next
generation shares its prefixes most). Results are exact integers and identical with and
without the cache.
"""

from __future__ import annotations

import logging
import math

import numba
import numpy as np

from toolkit.grid import population, raycast
from toolkit.grid.beams import Beams
from toolkit.grid.cache import CachedResult, LruCache, checkpoint_scans, prefix_digests
from toolkit.grid.fitness import DUCKETT_WEIGHT, FitnessResult, _as_population
from toolkit.grid.planner import Planner, pack_bases
from toolkit.grid.spec import GridSpec, lattice_index

logger = logging.getLogger(__name__)

#: Default byte budget of the checkpoint and result cache.
DEFAULT_CACHE_BYTES = 256 * 2**20


class FitnessEvaluator:
    """Duckett fitness of populations of candidate trajectories over one log's beams.

    Parameters
    ----------
    beams : Beams
        From :func:`~toolkit.grid.beams.prepare_beams`; candidates have one pose per scan.
    resolution : float
        Cell side, metres.
    weight : float
        ``w`` in ``F = MC1 + w MC2``.
    checkpoints : int
        Prefix checkpoints per trajectory (every ``ceil(N / checkpoints)`` scans).
    cache_bytes : int
        Budget of the checkpoint and result cache; 0 turns all caching and sharing off.

    Not thread-safe: one evaluator per Python thread (each call is parallel inside).

    Attributes
    ----------
    spec : GridSpec or None
        The grid all candidates are traced into; grows (never shrinks) as candidates need.
    stats : dict
        Running totals: ``candidates``, ``traced_scans``, ``reused_scans``,
        ``result_hits``, ``checkpoint_scans`` (scans traced to build checkpoints).
    """

    def __init__(self, beams: Beams, resolution: float = 0.1, weight: float = DUCKETT_WEIGHT,
                 *, checkpoints: int = 16, cache_bytes: int = DEFAULT_CACHE_BYTES):
        self.beams = beams
        self.resolution = float(resolution)
        self.weight = float(weight)
        self.spec: GridSpec | None = None
        self._inv = 1.0 / self.resolution
        self._lx = np.ascontiguousarray(beams.local[..., 0])
        self._ly = np.ascontiguousarray(beams.local[..., 1])
        self._reach = int(math.ceil(beams.reach() * self._inv)) + 2
        self._recip = raycast.reciprocal_table()
        self._grids: tuple[np.ndarray, np.ndarray] | None = None
        self._best: np.ndarray | None = None
        every = max(1, math.ceil(beams.n_scans / max(1, int(checkpoints))))
        self._scans = checkpoint_scans(beams.n_scans, every)
        self.cache = LruCache(cache_bytes) if cache_bytes > 0 else None
        self.stats = dict.fromkeys(("candidates", "traced_scans", "reused_scans", "result_hits",
                                    "checkpoint_scans"), 0)

    def evaluate(self, poses: np.ndarray) -> FitnessResult:
        """Fitness of every candidate.

        Parameters
        ----------
        poses : ndarray, shape (P, N, 3) or (N, 3)
            Candidate trajectories, one pose per scan.

        Returns
        -------
        FitnessResult
            Arrays of shape (P,) (P = 1 for a single trajectory).
        """
        poses = _as_population(poses)
        if poses.shape[1] != self.beams.n_scans:
            raise ValueError(f"{poses.shape[1]} poses per candidate for {self.beams.n_scans} scans")
        if not np.all(np.isfinite(poses)):
            raise ValueError("candidate poses must be finite")
        rows = np.zeros((len(poses), 3), np.int64)
        if len(poses) == 0:
            return FitnessResult.from_counts(rows, self.weight)
        self.reserve(poses)
        self.stats["candidates"] += len(poses)
        if self.cache is None:
            self._trace(poses, np.zeros(len(poses), np.int64), np.full(len(poses), -1), [], rows)
        else:
            self._evaluate_cached(poses, rows)
        result = FitnessResult.from_counts(rows, self.weight)
        self._best = poses[int(np.argmin(result.f))].copy()
        return result

    def _evaluate_cached(self, poses: np.ndarray, rows: np.ndarray) -> None:
        """Fill ``rows`` reusing cached results and checkpoints (module docstring)."""
        # The previous call's best candidate joins as a non-traced member: a GA's next
        # generation shares its prefixes most, and the checkpoints are built only if shared.
        pool = poses if self._best is None else np.concatenate([poses, self._best[None]])
        prefix, full = prefix_digests(pool, self._scans)
        todo, duplicates, answered = self._reuse_results(poses, full, rows)
        sharers = answered + list(range(len(poses), len(pool)))
        start_scan, start_base, bases = Planner(self, pool, prefix).starts(todo, sharers)
        pool_rows = np.zeros((len(pool), 3), np.int64)
        self._trace(pool, start_scan, start_base, bases, pool_rows)
        rows[todo] = pool_rows[todo]
        for p, rep in duplicates.items():
            rows[p] = rows[rep]
        for p in todo:
            self.cache.put(("result", full[p]), CachedResult(poses[p].copy(), rows[p].copy()))

    # -- internals shared with the planner --------------------------------------------------

    @property
    def checkpoint_scans(self) -> np.ndarray:
        return self._scans

    def kernel_geometry(self) -> tuple:
        """``(lx, ly, hit, inv, row0, col0, width, recip)``, the kernels' common arguments."""
        row0, col0 = self.spec.offset
        return (self._lx, self._ly, self.beams.hit, self._inv, row0, col0, self.spec.shape[1],
                self._recip)

    def thread_grids(self) -> tuple[np.ndarray, np.ndarray]:
        """Per-thread flat ``(emp, occ)`` grids, (T, H * W) int32, zero between uses."""
        n_threads = numba.get_num_threads()
        size = self.spec.shape[0] * self.spec.shape[1]
        if self._grids is None or self._grids[0].shape != (n_threads, size):
            self._grids = (np.zeros((n_threads, size), np.int32),
                           np.zeros((n_threads, size), np.int32))
        return self._grids

    def reserve(self, poses: np.ndarray) -> GridSpec:
        """Grow :attr:`spec` to hold every robot cell of ``poses`` (P, N, 3) or (N, 3) plus
        the beams' reach, with a margin; returns it."""
        poses = np.asarray(poses, dtype=np.float64)
        x, y = poses[..., 0], poses[..., 1]
        lo = lattice_index(np.array([x.min(), y.min()]), self.resolution)
        hi = lattice_index(np.array([x.max(), y.max()]), self.resolution)
        reach = self._reach
        needed = GridSpec.from_cells(self.resolution, lo[1] - reach, lo[0] - reach,
                                     hi[1] + reach, hi[0] + reach)
        if self.spec is not None and self.spec.covers(needed):
            return self.spec
        grown = needed if self.spec is None else self.spec.union(needed)
        pad = max(8, reach // 2)
        (r_lo, c_lo, r_hi, c_hi) = grown._cell_box()
        self.spec = GridSpec.from_cells(self.resolution, r_lo - pad, c_lo - pad, r_hi + pad,
                                        c_hi + pad)
        self._grids = None
        logger.debug("fitness grid grown to %s", self.spec)
        return self.spec

    def _reuse_results(self, poses: np.ndarray, full: list[bytes], rows: np.ndarray):
        """Fill ``rows`` of candidates scored before: ``(todo, duplicates, answered)``, the
        candidates to trace, in-call duplicates ``{p: first}``, and the cache-answered."""
        todo, duplicates, first, answered = [], {}, {}, []
        for p, digest in enumerate(full[: len(poses)]):
            rep = first.get(digest)
            if rep is not None and np.array_equal(poses[p], poses[rep]):
                duplicates[p] = rep
                continue
            cached = self.cache.get(("result", digest), poses[p])
            if cached is not None:
                rows[p] = cached.row
                answered.append(p)
                continue
            first.setdefault(digest, p)
            todo.append(p)
        self.stats["result_hits"] += len(duplicates) + len(answered)
        return todo, duplicates, answered

    def _trace(self, poses: np.ndarray, start_scan: np.ndarray, start_base: np.ndarray,
               bases: list, rows: np.ndarray) -> None:
        """Run the population kernel on candidates with ``start_scan >= 0``."""
        emp_t, occ_t = self.thread_grids()
        base_emp, base_occ, base_meta = pack_bases(bases, self.spec)
        traced = start_scan >= 0
        self.stats["traced_scans"] += int((poses.shape[1] - start_scan[traced]).sum())
        self.stats["reused_scans"] += int(start_scan[traced].sum())
        work = np.where(traced, poses.shape[1] - start_scan, 0)
        order, bounds = population.balance(work, len(emp_t))
        population.evaluate_population(poses, *self.kernel_geometry(), start_scan.astype(np.int64),
                                       start_base.astype(np.int64), base_emp, base_occ, base_meta,
                                       order, bounds, emp_t, occ_t, rows)
