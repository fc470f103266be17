"""``slamkit bench fitness``: Duckett fitness of a GA-like population on freiburg-079.

The population is the reference trajectory perturbed as the GA of
duckett-genetic-algorithm-slam.md (section IV.A) perturbs odometry: the increments are split
into 3 m segments and each candidate scales every segment's translation by ``1 + Δδ_k`` and
rotation by ``1 + Δα_k``, both uniform in ±2 %. Timed on the same candidates, each figure
the median of ``repeats`` runs:

* the fast path, a fresh :class:`FitnessEvaluator` per repeat (nothing cached yet; the
  headline ``ms_per_candidate``);
* the plain kernel (:func:`~toolkit.grid.raycast.plain_kernel`, as in
  :func:`~toolkit.grid.counts.plain_count_grid`, + numpy reductions) into a grid of the same
  size, single-threaded;
* the same with caching off (``nocache_ms_per_candidate``);
* the fast path on a "converged" generation (:func:`converged_children`: children sharing
  the best string's genes up to a random segment), scored by an evaluator that has already
  scored the parent generation (``cached_ms_per_candidate``).
"""

from __future__ import annotations

import logging
import time
from typing import Any

import numba
import numpy as np

from toolkit import se2
from toolkit.datasets import shared_carmen_log
from toolkit.grid import raycast
from toolkit.grid.beams import Beams, prepare_beams
from toolkit.grid.counts import CountGrid
from toolkit.grid.evaluator import FitnessEvaluator
from toolkit.grid.fitness import FitnessResult, grid_counts
from toolkit.grid.spec import GridSpec
from toolkit.registry import register_benchmark

logger = logging.getLogger(__name__)

LOG_FILE = "freiburg-079-corrected.log.gz"
SEGMENT_LENGTH = 3.0
MAX_CORRECTION = 0.02
RESOLUTION, BEAM_STEP, RANGE_CUT, WEIGHT = 0.1, 5, 8.0, 0.3


def segment_index(increments: np.ndarray, length: float = SEGMENT_LENGTH) -> np.ndarray:
    """Segment of every increment (N - 1,): travelled distance before it // ``length``."""
    travelled = np.concatenate([[0.0], np.cumsum(np.hypot(increments[:-1, 0],
                                                          increments[:-1, 1]))])
    return (travelled // length).astype(np.int64)


def perturbed_trajectories(start: np.ndarray, increments: np.ndarray, segments: np.ndarray,
                           genes: np.ndarray) -> np.ndarray:
    """Chain corrected increments: genes (P, S, 2) of ``(Δδ_k, Δα_k)`` per segment.

    Returns
    -------
    ndarray, shape (P, N, 3)
    """
    out = np.empty((len(genes), len(increments) + 1, 3))
    for p, g in enumerate(genes):
        scaled = increments * np.column_stack([1.0 + g[segments, 0], 1.0 + g[segments, 0],
                                               1.0 + g[segments, 1]])
        out[p] = se2.chain(start, scaled)
    return out


def load_benchmark_log():
    """freiburg-079 from the data path, or :class:`DatasetNotFoundError`."""
    return shared_carmen_log(LOG_FILE, "the fitness benchmark")

def _median_s(run, repeats: int) -> tuple[float, Any]:
    times, out = [], None
    for _ in range(repeats):
        start = time.perf_counter()
        out = run()
        times.append(time.perf_counter() - start)
    return float(np.median(times)), out


def _plain(population: np.ndarray, beams: Beams, spec: GridSpec) -> FitnessResult:
    """The plain kernel per candidate into ``spec`` (which must hold every cell: the bounds
    check of :func:`plain_count_grid` is left out of the timing), then numpy reductions."""
    rows = []
    row0, col0 = spec.offset
    for poses in population:
        grid = CountGrid.zeros(spec)
        raycast.plain_kernel(poses, beams.local, beams.hit, 1.0 / RESOLUTION, row0, col0,
                             grid.occupied, grid.empty)
        rows.append(grid_counts(grid))
    return FitnessResult.from_counts(np.array(rows), WEIGHT)


def _warm_up(beams: Beams, population: np.ndarray) -> None:
    """Compile (or load) every kernel on a two-scan slice, untimed."""
    small = Beams(beams.local[:2], beams.hit[:2])
    shared = population[:2, :2].copy()
    shared[1, 0] = shared[0, 0]  # one shared checkpoint: the checkpoint kernel loads too
    FitnessEvaluator(small, RESOLUTION, WEIGHT).evaluate(shared)
    _plain(population[:1, :2], small, FitnessEvaluator(small).reserve(population[:1, :2]))


@register_benchmark("fitness", "Duckett fitness of 50 candidate trajectories, freiburg-079; "
                    "ratio to a plain numba Bresenham")
def bench_fitness(population: int = 50, repeats: int = 3, seed: int = 0) -> dict[str, Any]:
    """Time the Duckett fitness of ``population`` candidates for freiburg-079.

    Returns
    -------
    dict
        ``ms_per_candidate`` (fresh evaluator, wall time / population, all threads),
        ``readings_per_s`` (beams traced per second), ``plain_ms_per_candidate``,
        ``speedup_vs_plain``, ``nocache_ms_per_candidate`` (caching off),
        ``cached_ms_per_candidate`` and ``cached_traced_fraction`` (scans traced, checkpoints
        included, over population × scans) for the converged generation, ``matches_plain``
        (every candidate of both generations, exact) and the settings.
    """
    log = load_benchmark_log()
    beams = prepare_beams(log.scans, beam_step=BEAM_STEP, range_cut=RANGE_CUT)
    rng = np.random.default_rng(seed)
    reference = log.reference.poses
    increments = se2.between(reference[:-1], reference[1:])
    segments = segment_index(increments)
    n_genes = int(segments.max()) + 1
    genes = rng.uniform(-MAX_CORRECTION, MAX_CORRECTION, (population, n_genes, 2))
    candidates = perturbed_trajectories(reference[0], increments, segments, genes)
    _warm_up(beams, candidates)

    fast_s, fast = _median_s(lambda: FitnessEvaluator(beams, RESOLUTION, WEIGHT)
                             .evaluate(candidates), repeats)
    nocache_s, _ = _median_s(lambda: FitnessEvaluator(beams, RESOLUTION, WEIGHT, cache_bytes=0)
                             .evaluate(candidates), repeats)
    spec = FitnessEvaluator(beams, RESOLUTION, WEIGHT).reserve(candidates)
    plain_s, plain = _median_s(lambda: _plain(candidates, beams, spec), repeats)
    children = converged_children(genes, int(np.argmin(fast.f)), rng)
    kids = perturbed_trajectories(reference[0], increments, segments, children)
    cached_s, traced, cached = _converged_generation(beams, candidates, kids, repeats)
    kids_plain = _plain(kids, beams, FitnessEvaluator(beams).reserve(kids))
    readings = population * beams.n_scans * beams.beams_per_scan
    logger.debug("fitness of %d candidates: %.1f ms fast, %.1f ms plain", population,
                1e3 * fast_s, 1e3 * plain_s)
    return {
        "ms_per_candidate": 1e3 * fast_s / population,
        "readings_per_s": readings / fast_s,
        "plain_ms_per_candidate": 1e3 * plain_s / population,
        "speedup_vs_plain": plain_s / fast_s,
        "nocache_ms_per_candidate": 1e3 * nocache_s / population,
        "cached_ms_per_candidate": 1e3 * cached_s / population,
        "cached_traced_fraction": traced,
        "matches_plain": _same(fast, plain) and _same(cached, kids_plain),
        "population": population,
        "scans": beams.n_scans,
        "beams_per_scan": beams.beams_per_scan,
        "threads": numba.get_num_threads(),
        "grid_cells": int(np.prod(spec.shape)),
        "repeats": repeats,
        "log": LOG_FILE,
    }


def converged_children(genes: np.ndarray, best: int, rng: np.random.Generator) -> np.ndarray:
    """A converged GA's next generation: child ``p`` copies the best string's genes for the
    segments before a uniform random ``k_p`` and keeps string ``p``'s own genes from ``k_p``
    on; child 0 is the best string itself (elitism). Genes (P, S, 2) in and out."""
    children = genes.copy()
    for p, k in enumerate(rng.integers(0, genes.shape[1], len(genes))):
        children[p, :k] = genes[best, :k]
    children[0] = genes[best]
    return children


def _converged_generation(beams, candidates, kids, repeats) -> tuple[float, float, FitnessResult]:
    """Median time of scoring ``kids`` after ``candidates`` with one evaluator, the fraction
    of their scans traced (checkpoint building included), and the last result."""
    times, traced, result = [], 0.0, None
    for _ in range(repeats):
        evaluator = FitnessEvaluator(beams, RESOLUTION, WEIGHT)
        evaluator.evaluate(candidates)
        before = dict(evaluator.stats)
        start = time.perf_counter()
        result = evaluator.evaluate(kids)
        times.append(time.perf_counter() - start)
        scans = sum(evaluator.stats[k] - before[k] for k in ("traced_scans", "checkpoint_scans"))
        traced = scans / (len(kids) * beams.n_scans)
    return float(np.median(times)), float(traced), result


def _same(a: FitnessResult, b: FitnessResult) -> bool:
    return all(np.array_equal(getattr(a, n), getattr(b, n)) for n in ("mc1", "mc2", "n_occupied"))
