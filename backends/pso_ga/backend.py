"""Omranpour & Shiry, "Reduced Search Space Algorithm for SLAM", as the ``pso-ga`` backend.

Every step, a PSO local search (section 3.1, :mod:`.local_search`) corrects the step's
odometry against the current map part. When :mod:`.loop_detector` sees a loop (or after
``forced_interval`` steps without one, with W2 = 0, 3.2.8), a GA global search (section 3.2)
corrects the steps since the loop's old step with Gaussian-spread part errors
(:mod:`.spreading`), scored by Eq. 6 and Eq. 7 combined by Pareto ranking (:mod:`.pareto`)
and evolved by :mod:`.operators`. Only obstacle cells are stored: one map, O(M) memory.
"""

from __future__ import annotations

import logging
import time

import numpy as np
from scipy.spatial import cKDTree

from backends.pso_ga import kernels, local_search, loop_detector, operators, pareto, spreading
from backends.pso_ga.config import PsoGaConfig
from toolkit import se2
from toolkit.backend import Backend, Estimate, Progress
from toolkit.errors import NotApplicableError
from toolkit.registry import register_backend
from toolkit.types import Log, Trajectory

logger = logging.getLogger(__name__)


def derived_bounds(odometry: np.ndarray, cfg: PsoGaConfig) -> np.ndarray:
    """Half-widths (3,) of the local search cube: the config's, or derived from the odometry."""
    step = np.hypot(odometry[:, 0], odometry[:, 1])
    trans = max(cfg.bound_fraction * float(np.median(step)) if len(step) else 0.0, 0.01)
    rot = np.abs(odometry[:, 2])
    turn = max(cfg.bound_fraction * float(np.percentile(rot, 95)) if len(rot) else 0.0, 0.01)
    return np.array([cfg.max_dx or trans, cfg.max_dy or trans, cfg.max_dtheta or turn])


class ObstacleMap:
    """Per-step hits (robot frame) and their world points and cell keys at the current poses."""

    def __init__(self, hits_local: list[np.ndarray], resolution: float):
        self.hits_local, self.resolution = hits_local, resolution
        self.world: list[np.ndarray] = [np.empty((0, 2))] * len(hits_local)
        self.keys: list[np.ndarray] = [np.empty(0, np.int64)] * len(hits_local)
        self._old = (0, np.empty(0, np.int64), np.empty(0, np.int64))

    def place(self, k: int, pose: np.ndarray) -> None:
        self.world[k] = se2.transform_points(pose, self.hits_local[k])
        self.keys[k] = local_search.cell_keys(self.world[k], self.resolution)
        if k < self._old[0]:
            self._old = (0, np.empty(0, np.int64), np.empty(0, np.int64))

    def old_map(self, end: int) -> tuple[np.ndarray, np.ndarray]:
        """Sorted fine and coarse (:data:`~.loop_detector.COARSE_CELL`) keys of the obstacles
        of steps ``0 .. end - 1``: rebuilt in one sort after a pose before ``end`` moved, else
        grown from the last call by inserting only the keys it lacked."""
        done, fine, coarse = self._old
        if end < done or done == 0:
            fine, coarse = self.unique(0, end)[0], self._coarse(0, end)
        else:
            fine = _insert_sorted(fine, self.unique(done, end)[0])
            coarse = _insert_sorted(coarse, self._coarse(done, end))
        self._old = (end, fine, coarse)
        return fine, coarse

    def _coarse(self, lo: int, hi: int) -> np.ndarray:
        pts = np.concatenate(self.world[lo:hi] + [np.empty((0, 2))])
        return np.unique(local_search.cell_keys(pts, loop_detector.COARSE_CELL))

    def unique(self, lo: int, hi: int) -> tuple[np.ndarray, np.ndarray]:
        """Sorted occupied keys and their counts over steps ``lo .. hi - 1``."""
        keys = np.concatenate(self.keys[max(lo, 0):hi] + [np.empty(0, np.int64)])
        return np.unique(keys, return_counts=True)


def _insert_sorted(sorted_keys: np.ndarray, unique_keys: np.ndarray) -> np.ndarray:
    """The union of two sorted unique key arrays, in O(len) without re-sorting the first."""
    new = unique_keys[~loop_detector.in_sorted(sorted_keys, unique_keys)]
    return np.insert(sorted_keys, np.searchsorted(sorted_keys, new), new)


#: Margin around the window's current obstacles of the dense cell mask of
#: :func:`~.kernels.window_cells`, metres, and the mask's largest size, cells.
BOX_MARGIN, BOX_MAX_CELLS = 3.0, 1 << 23


def _dense_box(points: np.ndarray, fixed: np.ndarray,
               resolution: float) -> tuple[np.ndarray, np.ndarray]:
    """``(row0, col0, H, W)`` of a box around ``points`` (N, 2) plus :data:`BOX_MARGIN`, and
    the row-major uint8 mask of the ``fixed`` keys inside it (an empty box if none fits)."""
    if len(points) == 0:
        return np.array([0, 0, 0, 0], np.int64), np.zeros(0, np.uint8)
    lo = local_search.split_keys(local_search.cell_keys(points.min(axis=0) - BOX_MARGIN,
                                                        resolution))
    hi = local_search.split_keys(local_search.cell_keys(points.max(axis=0) + BOX_MARGIN,
                                                        resolution))
    height, width = int(hi[0] - lo[0]) + 1, int(hi[1] - lo[1]) + 1
    if height * width > BOX_MAX_CELLS:
        return np.array([0, 0, 0, 0], np.int64), np.zeros(0, np.uint8)
    mask = np.zeros(height * width, np.uint8)
    rows, cols = local_search.split_keys(fixed)
    r, c = rows - lo[0], cols - lo[1]
    inside = (r >= 0) & (r < height) & (c >= 0) & (c < width)
    mask[r[inside] * width + c[inside]] = 1
    return np.array([lo[0], lo[1], height, width], np.int64), mask


def window_objectives_reference(cand_poses: np.ndarray, s: int, gmap: ObstacleMap,
                                fixed: np.ndarray, fixed_hits: int, w1: float, w2: float,
                                loop: tuple | None) -> np.ndarray:
    """``(Eq. 6, Eq. 7)`` of one candidate's poses of steps ``s .. k`` (both to maximise).

    The definition, one candidate at a time; :class:`WindowObjectives` computes the same for
    a whole generation with :func:`~.kernels.window_cells`.

    Eq. 6: observations per occupied cell of the whole map. Eq. 7: ``-W1`` (path cells on
    obstacle cells) ``- W2`` (mean nearest-neighbour distance, capped at 1 m, from the
    current scan to the old scans around the loop's old step; ``loop = (tree, k)``).
    """
    keys = [local_search.cell_keys(se2.transform_points(p, gmap.hits_local[s + i]),
                                   gmap.resolution) for i, p in enumerate(cand_poses)]
    cand = np.unique(np.concatenate(keys))
    new = cand[~loop_detector.in_sorted(fixed, cand)]
    hits = fixed_hits + sum(len(x) for x in keys)
    eq6 = hits / max(len(fixed) + len(new), 1)
    path = np.unique(local_search.cell_keys(cand_poses[:, :2], gmap.resolution))
    conflicts = np.count_nonzero(loop_detector.in_sorted(fixed, path)
                                 | loop_detector.in_sorted(cand, path))
    eq7 = -w1 * conflicts
    if loop is not None and w2 > 0:
        tree, k = loop
        pts = se2.transform_points(cand_poses[k - s], gmap.hits_local[k])
        if len(pts):
            eq7 -= w2 * float(np.minimum(tree.query(pts)[0], 1.0).mean())
    return np.array([eq6, eq7])


class WindowObjectives:
    """``(Eq. 6, Eq. 7)`` of candidate trajectories of the window ``s .. k`` (3.2.3).

    Eq. 6: observations per occupied cell of the whole map (steps before ``s`` fixed, the
    window's scans at the candidate poses). Eq. 7: ``-W1`` (distinct path cells on obstacle
    cells) ``- W2`` (mean nearest-neighbour distance, capped at 1 m, from the current scan to
    the old scans around the loop's old step). Both are maximised.

    Parameters
    ----------
    gmap : ObstacleMap
        The obstacle map; steps ``0 .. s - 1`` are read at their current poses.
    s, k : int
        First and last step of the window (the candidate poses are of ``s .. k``).
    w1, w2 : float
        Eq. 7 weights.
    old_step : int or None
        The loop's old step; None (or ``w2 == 0``) drops the W2 term.
    """

    def __init__(self, gmap: ObstacleMap, s: int, k: int, w1: float, w2: float,
                 old_step: int | None):
        self.fixed, counts = gmap.unique(0, s)
        hits = gmap.hits_local[s:k + 1]
        self.hits = np.ascontiguousarray(np.concatenate(hits + [np.empty((0, 2))]))
        self.owner = np.repeat(np.arange(len(hits), dtype=np.int64), [len(h) for h in hits])
        self.total_hits = int(counts.sum()) + len(self.hits)
        self.inv_res, self.w1, self.w2 = 1.0 / gmap.resolution, w1, w2
        self.box, self.fixed_in_box = _dense_box(
            np.concatenate(gmap.world[s:k + 1] + [np.empty((0, 2))]), self.fixed, gmap.resolution)
        self.current = gmap.hits_local[k]
        self.tree = None
        if old_step is not None and w2 > 0 and len(self.current):
            ref = np.concatenate(gmap.world[max(old_step - 2, 0):old_step + 3])
            self.tree = cKDTree(ref) if len(ref) else None

    def __call__(self, poses: np.ndarray) -> np.ndarray:
        """Objectives (P, 2) of candidate poses (P, k - s + 1, 3)."""
        new, conflicts = kernels.window_cells(np.ascontiguousarray(poses), self.hits,
                                              self.owner, self.fixed, self.fixed_in_box,
                                              self.box, self.inv_res)
        eq6 = self.total_hits / np.maximum(len(self.fixed) + new, 1)
        eq7 = -self.w1 * conflicts.astype(float)
        if self.tree is not None:
            c, s = np.cos(poses[:, -1, 2]), np.sin(poses[:, -1, 2])
            x, y = self.current[:, 0], self.current[:, 1]
            pts = np.stack([poses[:, -1, 0, None] + c[:, None] * x - s[:, None] * y,
                            poses[:, -1, 1, None] + s[:, None] * x + c[:, None] * y], axis=-1)
            dist = np.minimum(self.tree.query(pts.reshape(-1, 2))[0], 1.0)
            eq7 -= self.w2 * dist.reshape(len(poses), -1).mean(axis=1)
        return np.column_stack([eq6, eq7])


def global_search(increments: np.ndarray, poses: np.ndarray, s: int, k: int, gmap: ObstacleMap,
                  cfg: PsoGaConfig, rng: np.random.Generator, old_step: int | None,
                  w2: float) -> tuple[np.ndarray, list[float]]:
    """The GA of section 3.2 over increments ``s .. k - 1`` (M = k - s steps, L parts).

    Population ``population`` (mu) chromosomes, ``mu * offspring_per_parent`` offspring per
    generation; stops after ``generations`` or when the variance of the summed objectives of
    the population falls below ``variance_threshold`` (3.2.8). ``old_step`` is the loop's old
    step (None for a forced run), ``w2`` the Eq. 7 weight used.

    Returns
    -------
    errors : ndarray, shape (M, 3)
        Eq. 5 errors of the best chromosome, to add to the increments (m, m, rad).
    history : list of [float, float]
        Best Eq. 6 and best Eq. 7 of the population (each the maximum over the population,
        not necessarily of one individual), initial population included, per generation:
        the curves of the paper's Fig. 11.
    """
    m = k - s
    parts = min(cfg.parts, m)
    part_len = m / parts
    sigma = np.full(3, cfg.sigma_fraction * part_len)
    max_err = np.array([cfg.max_part_dx, cfg.max_part_dy, cfg.max_part_dtheta])
    bounds = spreading.chromosome_bounds(parts, max_err, part_len)
    objectives = WindowObjectives(gmap, s, k, cfg.w1, w2, old_step)

    def evaluate(pop: np.ndarray) -> np.ndarray:
        errors = spreading.spread_population(pop, m, sigma)
        return objectives(se2.chain(poses[s], increments[None, s:k] + errors))

    pop = spreading.random_chromosomes(cfg.population, bounds, rng)
    pop[0, spreading.ERROR_ROWS] = 0.0  # the current estimate (not in the paper)
    obj = evaluate(pop)
    history = [obj.max(axis=0).tolist()]
    lam = cfg.population * cfg.offspring_per_parent
    for gen in range(cfg.generations):
        off = operators.make_offspring(
            pop, lam, bounds, rng, crossover_probability=cfg.crossover_probability,
            second_half=gen >= cfg.generations / 2, mutation_probability=cfg.mutation_probability,
            c=cfg.mutation_scale, max_error=max_err, part_length=part_len)
        off_obj = evaluate(off)
        keys = pareto.scalar_order(np.vstack([obj, off_obj]), cfg.combine)
        ip, io = operators.select_survivors(keys[:len(pop)], keys[len(pop):], cfg.population,
                                            cfg.tournament_size, cfg.offspring_share, rng)
        if cfg.elitism:
            ip, io = operators.keep_elite(ip, io, keys[:len(pop)], keys[len(pop):])
        pop = np.concatenate([pop[ip], off[io]])
        obj = np.vstack([obj[ip], off_obj[io]])
        history.append(obj.max(axis=0).tolist())
        if np.var(pareto.scalar_order(obj, "weighted_sum")) < cfg.variance_threshold:
            break
    best = pop[int(np.argmin(pareto.scalar_order(obj, cfg.combine)))]
    return spreading.spread(best, m, sigma), history


@register_backend("pso-ga", config=PsoGaConfig, needs={"odometry", "scans"})
class PsoGaBackend(Backend):
    """PSO local search per step plus GA global search on loops (Omranpour & Shiry, 3.1-3.2)."""

    def run(self, log: Log, rng: np.random.Generator, progress: Progress | None = None) -> Estimate:
        """Process the log step by step; diagnostics: ``bounds``, ``local_scores``,
        ``loops`` (``[step, old_step, footprint, match]``), ``global_runs``
        (``[step, window_start, forced]``), ``global_fitness`` (best Eq. 6 and Eq. 7 per
        generation, per run), ``seconds``, ``config``."""
        cfg = self.config
        if log.scans is None:
            raise NotApplicableError("pso-ga needs laser scans")
        if len(log) < 2:
            raise NotApplicableError("pso-ga needs at least two log steps")
        from toolkit.grid import prepare_beams

        started = time.perf_counter()
        beams = prepare_beams(log.scans, beam_step=cfg.beam_step, range_cut=cfg.range_cut)
        gmap = ObstacleMap([beams.local[k][beams.hit[k]] for k in range(len(log))], cfg.resolution)
        bounds = derived_bounds(log.odometry, cfg)
        n = len(log)
        inc = log.odometry.copy()
        poses = np.empty((n, 3))
        poses[0] = log.initial_pose
        gmap.place(0, poses[0])
        diag = {"bounds": bounds.tolist(), "local_scores": [], "loops": [], "global_runs": [],
                "global_fitness": []}
        last_global = 0
        for k in range(1, n):
            part_keys, part_counts = gmap.unique(k - cfg.map_part_steps, k)
            score = local_search.step_score(cfg.local_score, poses[k - 1], log.odometry[k - 1],
                                            gmap.hits_local[k], part_keys, part_counts,
                                            cfg.resolution, cfg.map_part == "scan_window")
            delta, best = local_search.pso_search(
                score, bounds, rng, particles=cfg.particles, iterations=cfg.iterations,
                w=cfg.inertia, c1=cfg.c1, c2=cfg.c2, zero_particle=cfg.zero_particle)
            inc[k - 1] = log.odometry[k - 1] + delta
            poses[k] = se2.compose(poses[k - 1], inc[k - 1])
            gmap.place(k, poses[k])
            diag["local_scores"].append(best)
            if cfg.global_search and k - last_global > cfg.loop_cooldown:
                if self._global_step(k, inc, poses, gmap, rng, diag, last_global):
                    last_global = k
            if progress is not None:
                progress(k, n - 1)
        diag.update(seconds=time.perf_counter() - started, config=cfg.model_dump())
        return Estimate(trajectory=Trajectory(log.stamps, poses), diagnostics=diag)

    def _global_step(self, k, inc, poses, gmap, rng, diag, last_global) -> bool:
        """Detect a loop at step ``k`` and run the global search; True if it ran."""
        cfg = self.config
        old_end = k - cfg.loop_min_gap + 1
        old_step, w2 = None, cfg.w2
        if old_end > 0:
            fine, coarse = gmap.old_map(old_end)
            det = loop_detector.detect(
                poses[k, :2], gmap.world[k], poses[:old_end, :2], fine, coarse, cfg.resolution,
                radius=cfg.loop_radius, min_footprint=cfg.loop_min_footprint,
                max_match=cfg.loop_max_match)
            if det.loop:
                old_step = det.old_step
                diag["loops"].append([k, det.old_step, det.footprint, det.match])
        forced = old_step is None and cfg.forced_interval is not None and (
            k - last_global >= cfg.forced_interval)
        if old_step is None and not forced:
            return False
        s = max(old_step if old_step is not None else 0, k - cfg.window_steps)
        errors, history = global_search(inc, poses, s, k, gmap, cfg, rng, old_step,
                                        0.0 if forced else w2)
        inc[s:k] += errors
        poses[s:k + 1] = se2.chain(poses[s], inc[s:k])
        for j in range(s + 1, k + 1):
            gmap.place(j, poses[j])
        diag["global_runs"].append([k, s, bool(forced)])
        diag["global_fitness"].append(history)
        logger.info("pso-ga: global search at step %d over %d steps", k, k - s)
        return True
