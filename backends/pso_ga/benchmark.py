"""``slamkit bench pso-ga``: cost of the two searches' fitness evaluations, on freiburg-079.

Both are timed against their reference definitions (one candidate at a time, numpy) on the
same candidates in the same run:

* global search: one generation of ``lambda = 70`` offspring over a window of ``M = 400``
  steps (the defaults' largest), Eq. 6 and Eq. 7 by :class:`~.backend.WindowObjectives`
  against :func:`~.backend.window_objectives_reference`;
* local search: one PSO iteration of 10 particles, Eq. 1 by
  :func:`~.local_search.step_score` against :func:`~.local_search.eq1_score` per particle.

The map is the log's reference trajectory (the window at steps 3000-3400, past the first
loop); candidates are the paper's random chromosomes (3.2.2) and a random cube of
corrections (3.1). Each figure is the median of ``repeats`` runs.
"""

from __future__ import annotations

import statistics
import time
from typing import Any

import numpy as np
from scipy.spatial import cKDTree

from backends.pso_ga import local_search, spreading
from backends.pso_ga.backend import (ObstacleMap, WindowObjectives, derived_bounds,
                                     window_objectives_reference)
from backends.pso_ga.config import PsoGaConfig
from toolkit import se2
from toolkit.datasets import shared_carmen_log
from toolkit.grid import prepare_beams
from toolkit.registry import register_benchmark

LOG_FILE = "freiburg-079-corrected.log.gz"
WINDOW = (3000, 3400)


def _median_s(fn, repeats: int) -> float:
    times = []
    for _ in range(repeats):
        started = time.perf_counter()
        fn()
        times.append(time.perf_counter() - started)
    return statistics.median(times)


@register_benchmark("pso-ga", "PSO+GA fitness: one GA generation (70 x 400 steps, Eq. 6-7) and "
                    "one PSO iteration (Eq. 1) on freiburg-079; ratio to the per-candidate "
                    "definitions")
def bench_pso_ga(repeats: int = 3, seed: int = 0) -> dict[str, Any]:
    """Time the fast evaluations against the definitions; see the module docstring.

    Returns
    -------
    dict
        ``global_ms_per_candidate``, ``global_reference_ms_per_candidate``,
        ``global_speedup``, ``local_us_per_particle``, ``local_reference_us_per_particle``,
        ``local_speedup``, ``window_steps``, ``offspring``, ``particles``, ``max_abs_difference``
        (largest difference of any objective between the two paths).
    """
    log = shared_carmen_log(LOG_FILE, "the pso-ga benchmark")
    cfg = PsoGaConfig()
    rng = np.random.default_rng(seed)
    poses = log.reference.poses
    beams = prepare_beams(log.scans, beam_step=cfg.beam_step, range_cut=cfg.range_cut)
    gmap = ObstacleMap([beams.local[k][beams.hit[k]] for k in range(len(log))], cfg.resolution)
    for k in range(len(log)):
        gmap.place(k, poses[k])

    s, k = WINDOW
    m = k - s
    lam = cfg.population * cfg.offspring_per_parent
    max_err = np.array([cfg.max_part_dx, cfg.max_part_dy, cfg.max_part_dtheta])
    bounds = spreading.chromosome_bounds(cfg.parts, max_err, m / cfg.parts)
    pop = spreading.random_chromosomes(lam, bounds, rng)
    sigma = np.full(3, cfg.sigma_fraction * m / cfg.parts)
    inc = se2.between(poses[:-1], poses[1:])
    cands = se2.chain(poses[s], inc[None, s:k] + spreading.spread_population(pop, m, sigma))
    old_step = 40
    fast = WindowObjectives(gmap, s, k, cfg.w1, cfg.w2, old_step)
    fixed, counts = gmap.unique(0, s)
    loop = (cKDTree(np.concatenate(gmap.world[old_step - 2:old_step + 3])), k)

    def reference():
        return np.array([window_objectives_reference(c, s, gmap, fixed, int(counts.sum()),
                                                     cfg.w1, cfg.w2, loop) for c in cands])

    diff = float(np.abs(fast(cands) - reference()).max())
    global_fast = _median_s(lambda: fast(cands), repeats)
    global_ref = _median_s(reference, repeats)

    cube = derived_bounds(log.odometry, cfg)
    step = 3200
    map_keys, map_counts = gmap.unique(step - cfg.map_part_steps, step)
    hits = gmap.hits_local[step]
    deltas = rng.uniform(-cube, cube, size=(cfg.particles, 3))
    score = local_search.step_score("eq1", poses[step - 1], inc[step - 1], hits, map_keys,
                                    map_counts, cfg.resolution)

    def local_reference():
        return [local_search.eq1_score(map_keys, map_counts, local_search.cell_keys(
            se2.transform_points(se2.compose(poses[step - 1], inc[step - 1] + d), hits),
            cfg.resolution)) for d in deltas]

    diff = max(diff, float(np.abs(score(deltas) - local_reference()).max()))
    local_fast = _median_s(lambda: score(deltas), max(repeats, 20))
    local_ref = _median_s(local_reference, max(repeats, 20))
    return {
        "global_ms_per_candidate": 1e3 * global_fast / lam,
        "global_reference_ms_per_candidate": 1e3 * global_ref / lam,
        "global_speedup": global_ref / global_fast,
        "local_us_per_particle": 1e6 * local_fast / cfg.particles,
        "local_reference_us_per_particle": 1e6 * local_ref / cfg.particles,
        "local_speedup": local_ref / local_fast,
        "window_steps": m, "offspring": lam, "particles": cfg.particles,
        "max_abs_difference": diff,
    }
