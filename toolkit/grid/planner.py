"""Which checkpoint each candidate of one :meth:`FitnessEvaluator.evaluate` call starts from.

Checkpoint ``j`` of candidate ``p`` is the count grid of its first ``scans[j]`` scans, keyed
``(scans[j], prefix[p][j])`` (:func:`toolkit.grid.cache.prefix_digests`). A candidate starts
from the deepest of: a cached checkpoint of its own prefix (verified), or a checkpoint that
at least two candidates of this call share (traced ones, or "sharers": candidates answered
from the result cache and the previous call's best), which is built here once. New checkpoints are
built by chains of snapshots (:func:`toolkit.grid.population.build_checkpoints`): a chain
traces one candidate from its deepest available base and snapshots at every new checkpoint
on the way; a chain that branches continues as new chains in a later round.
"""

from __future__ import annotations

from collections import Counter
from dataclasses import dataclass, field

import numpy as np

from toolkit.grid import population
from toolkit.grid.cache import Checkpoint
from toolkit.grid.spec import GridSpec

Key = tuple[int, bytes]


@dataclass
class _Chain:
    base: Key | None
    start: int
    #: (candidate traced up to this snapshot, checkpoint key); candidates of one chain
    #: share every prefix up to their own snapshot's predecessor.
    snaps: list[tuple[int, Key]] = field(default_factory=list)
    round: int = 0


def pack_bases(bases: list[Checkpoint], spec: GridSpec):
    """Concatenated crops and ``(offset, box in grid coordinates)`` rows for the kernels."""
    if not bases:
        return np.zeros(1, np.int32), np.zeros(1, np.int32), np.zeros((1, 9), np.int64)
    row0, col0 = spec.offset
    meta = np.zeros((len(bases), 9), np.int64)
    offset = 0
    for i, ckpt in enumerate(bases):
        meta[i, 0] = offset
        meta[i, 1:] = _shift_box(ckpt.box, -row0, -col0)
        offset += ckpt.emp.size
    return (np.concatenate([c.emp.ravel() for c in bases]),
            np.concatenate([c.occ.ravel() for c in bases]), meta)


def _shift_box(box: np.ndarray, d_row: int, d_col: int) -> np.ndarray:
    """``box`` moved by whole cells; an empty half (no cell) stays empty."""
    out = np.array(box, dtype=np.int64)
    for half in (0, 4):
        if out[half + 1] >= out[half]:
            out[half:half + 2] += d_row
            out[half + 2:half + 4] += d_col
    return out


class Planner:
    """Start checkpoints for one population (see the module docstring)."""

    def __init__(self, evaluator, poses: np.ndarray, prefix: list[list[bytes]]):
        self.ev, self.poses, self.prefix = evaluator, poses, prefix
        self.scans = [int(k) for k in evaluator.checkpoint_scans]
        self.known: dict[Key, Checkpoint] = {}

    def key(self, p: int, j: int) -> Key:
        return self.scans[j], self.prefix[p][j]

    def starts(self, todo: list[int], sharers: list[int] = ()):
        """``(start_scan, start_base, bases)`` for the population kernel.

        ``todo`` are the candidates to trace (the others get start scan -1); ``sharers`` are
        not traced but count as holders of their prefixes.
        """
        cached = {p: self._deepest_cached(p) for p in todo}
        target, reps = self._shared_targets(todo, sharers, cached)
        self._build(list(reps.items()))
        n_cand = len(self.poses)
        start_scan, start_base = np.full(n_cand, -1, np.int64), np.full(n_cand, -1, np.int64)
        bases, index = [], {}
        for p in todo:
            j = target.get(p, cached[p])
            start_scan[p] = 0
            if j >= 0:
                ckpt = self.known[self.key(p, j)]
                start_scan[p] = ckpt.scan
                start_base[p] = index.setdefault(id(ckpt), len(bases))
                if start_base[p] == len(bases):
                    bases.append(ckpt)
        return start_scan, start_base, bases

    def _shared_targets(self, todo, sharers, cached):
        """Per candidate, the deepest checkpoint deeper than its cached one that another
        candidate or a sharer holds too: ``({p: j}, {key: candidate that builds it})``."""
        n_ckpt = len(self.scans)
        shared = Counter(self.key(p, j) for p in todo for j in range(cached[p] + 1, n_ckpt))
        shared.update(self.key(p, j) for p in sharers for j in range(n_ckpt))
        target, reps = {}, {}
        for p in todo:
            j = next((j for j in range(n_ckpt - 1, cached[p], -1)
                      if shared[self.key(p, j)] >= 2), None)
            if j is None:
                continue
            rep, k = reps.setdefault(self.key(p, j), p), self.scans[j]
            if rep == p or np.array_equal(self.poses[p, :k], self.poses[rep, :k]):
                target[p] = j
        return target, reps

    def _deepest_cached(self, p: int, below: int | None = None) -> int:
        """Deepest ``j`` (below ``below``) whose checkpoint is known or cached and verified,
        -1 if none."""
        top = len(self.scans) if below is None else below
        for j in range(top - 1, -1, -1):
            key = self.key(p, j)
            if key in self.known:
                return j
            ckpt = self.ev.cache.get(key, self.poses[p])
            if ckpt is not None:
                self.known[key] = ckpt
                return j
        return -1

    def _build(self, nodes: list[tuple[Key, int]]) -> None:
        """Build the checkpoints ``nodes`` (key, candidate holding that prefix) by chains."""
        wanted = {key: p for key, p in nodes if key not in self.known}
        chains: list[_Chain] = []
        tail: dict[Key, int] = {}
        owner: dict[Key, int] = {}
        for key, p in sorted(wanted.items(), key=lambda item: item[0][0]):
            base = self._base_of(p, self.scans.index(key[0]), wanted)
            if base is not None and base in tail:
                c = tail.pop(base)
            else:
                rnd = chains[owner[base]].round + 1 if base in owner else 0
                chains.append(_Chain(base, 0 if base is None else base[0], round=rnd))
                c = len(chains) - 1
            chains[c].snaps.append((p, key))
            tail[key], owner[key] = c, c
        for rnd in range(max((c.round for c in chains), default=-1) + 1):
            self._run_round([c for c in chains if c.round == rnd])

    def _base_of(self, p: int, j: int, wanted: dict[Key, int]) -> Key | None:
        """Deepest checkpoint below ``j`` of ``p``'s prefix: cached, or to be built from a
        candidate whose prefix equals ``p``'s (checked exactly); None for an empty grid."""
        cached = self._deepest_cached(p, j)
        for jj in range(j - 1, cached, -1):
            key = self.key(p, jj)
            if key in wanted:
                scan, q = key[0], wanted[key]
                if q == p or np.array_equal(self.poses[p, :scan], self.poses[q, :scan]):
                    return key
        return None if cached < 0 else self.key(p, cached)

    def _run_round(self, chains: list[_Chain]) -> None:
        spec = self.ev.spec
        bases = list({id(self.known[c.base]): self.known[c.base] for c in chains
                      if c.base is not None}.values())
        where = {id(b): i for i, b in enumerate(bases)}
        base_emp, base_occ, base_meta = pack_bases(bases, spec)
        task_base = np.array([-1 if c.base is None else where[id(self.known[c.base])]
                              for c in chains], np.int64)
        task_snaps = np.cumsum([0] + [len(c.snaps) for c in chains]).astype(np.int64)
        snaps = [s for c in chains for s in c.snaps]
        size = spec.shape[0] * spec.shape[1]
        snap_emp = np.zeros((len(snaps), size), np.int32)
        snap_occ = np.zeros((len(snaps), size), np.int32)
        snap_box = np.zeros((len(snaps), 8), np.int64)
        emp_t, occ_t = self.ev.thread_grids()
        snap_scan = np.array([key[0] for _, key in snaps], np.int64)
        population.build_checkpoints(
            self.poses, *self.ev.kernel_geometry(), task_base,
            np.array([c.start for c in chains], np.int64), task_snaps, snap_scan,
            np.array([p for p, _ in snaps], np.int64), base_emp, base_occ, base_meta, emp_t,
            occ_t, snap_emp, snap_occ, snap_box)
        self.ev.stats["checkpoint_scans"] += sum(c.snaps[-1][1][0] - c.start for c in chains)
        row0, col0 = spec.offset
        for m, (p, key) in enumerate(snaps):
            scan, box = key[0], snap_box[m]
            grid = (slice(box[0], box[1] + 1), slice(box[2], box[3] + 1))
            ckpt = Checkpoint(scan, self.poses[p, :scan].copy(), _shift_box(box, row0, col0),
                              snap_emp[m].reshape(spec.shape)[grid].copy(),
                              snap_occ[m].reshape(spec.shape)[grid].copy())
            self.known[key] = ckpt
            self.ev.cache.put(key, ckpt)
