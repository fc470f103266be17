"""The genetic algorithm of Duckett, "A genetic algorithm for simultaneous localization and
mapping" (sections III–V), as the ``duckett-ga`` backend.

A string is a vector of per-segment odometry correction factors (:mod:`.segments`); its
fitness is that of the occupancy grid built from the scans along the trajectory it encodes,
``F = MC1 + w MC2`` (section IV.B, computed by :mod:`toolkit.grid`); the population evolves by
ranking selection, uniform crossover and mutation (:mod:`.operators`).
"""

from __future__ import annotations

import logging
import time
from collections.abc import Callable

import numpy as np

from backends.duckett_ga import operators, segments
from backends.duckett_ga.config import DuckettGAConfig
from toolkit.backend import Backend, Estimate, Progress
from toolkit.errors import NotApplicableError
from toolkit.registry import register_backend
from toolkit.types import Log, Trajectory

logger = logging.getLogger(__name__)

#: ``fitness(poses)``: poses (P, N, 3) of P candidate trajectories -> F (P,), lower is better.
FitnessFunction = Callable[[np.ndarray], np.ndarray]
#: ``factory(log, config)`` -> the fitness function of that log.
FitnessFactory = Callable[[Log, DuckettGAConfig], FitnessFunction]


def grid_fitness(log: Log, config: DuckettGAConfig) -> FitnessFunction:
    """The map-quality fitness of section IV.B on the log's scans.

    ``F = MC1 + w MC2`` with MC2 the occupied bounding-box area (``compactness="bbox"``), or
    ``F = MC1 + w n_occupied`` (``compactness="occupied_cells"``).
    """
    if log.scans is None:
        raise NotApplicableError("duckett-ga needs laser scans to build its candidate maps")
    from toolkit.grid import FitnessEvaluator, prepare_beams

    beams = prepare_beams(log.scans, beam_step=config.beam_step, range_cut=config.range_cut)
    evaluator = FitnessEvaluator(beams, resolution=config.resolution, weight=config.weight)

    def fitness(poses: np.ndarray) -> np.ndarray:
        result = evaluator.evaluate(poses)
        if config.compactness == "bbox":
            return np.asarray(result.f, dtype=float)
        return np.asarray(result.mc1, dtype=float) + config.weight * np.asarray(
            result.n_occupied, dtype=float)

    return fitness


class _Problem:
    """A log, its segmentation and a fitness: chromosomes (P, G) -> trajectories and F."""

    def __init__(self, log: Log, config: DuckettGAConfig, fitness: FitnessFunction):
        self.log, self.config, self.fitness = log, config, fitness
        self.segmentation = segments.segment_odometry(log.odometry, config.segment_length)
        self.bounds = segments.gene_bounds(
            self.segmentation.count, config.distance_bound, config.rotation_limit)
        self.evaluations = 0

    def poses(self, chromosomes: np.ndarray) -> np.ndarray:
        return segments.candidate_trajectories(
            self.log.odometry, self.log.initial_pose, self.segmentation, chromosomes,
            self.config.rotation_mode)

    def evaluate(self, chromosomes: np.ndarray) -> np.ndarray:
        chromosomes = np.atleast_2d(chromosomes)
        f = np.asarray(self.fitness(self.poses(chromosomes)), dtype=float).reshape(-1)
        if f.shape != (len(chromosomes),):
            raise ValueError(f"fitness returned shape {f.shape} for {len(chromosomes)} strings")
        self.evaluations += len(chromosomes)
        return f


def initial_population(bounds: np.ndarray, config: DuckettGAConfig,
                       rng: np.random.Generator) -> np.ndarray:
    """Generation 1: uniform in the gene ranges (IV.A), or the ``init="odometry"`` variant."""
    p = config.population_size
    if config.init == "uniform":
        return operators.uniform_genes((p, len(bounds)), bounds, rng)
    population = rng.normal(0.0, config.init_sigma, size=(p, len(bounds))) * bounds
    population = np.clip(population, -bounds, bounds)
    population[0] = 0.0
    return population


def refine(problem: _Problem, start: np.ndarray, start_f: float, config: DuckettGAConfig,
           rng: np.random.Generator) -> tuple[np.ndarray, float, list[float]]:
    """Coordinate descent on one string (the local search of section VI, a variant).

    Moves ``gene ± step`` (clipped to the range) are tried a batch of ``population_size``
    candidates per fitness call, over the genes in a random order; the best improving move of
    a batch is taken. A sweep over all genes with no improvement halves the steps. Stops when
    ``refinement_evaluations`` are spent.

    Returns
    -------
    best string, its fitness, and the fitness after each batch.
    """
    x, fx = start.copy(), float(start_f)
    step = config.refinement_step * problem.bounds
    budget, trace = config.refinement_evaluations, []
    order, cursor, improved = rng.permutation(len(x)), 0, False
    per_batch = max(1, config.population_size // 2)
    while budget >= 2:
        if cursor >= len(order):
            step = step if improved else step / 2
            order, cursor, improved = rng.permutation(len(x)), 0, False
        genes = order[cursor : cursor + min(per_batch, budget // 2)]
        cursor += len(genes)
        cand = np.repeat(x[None], 2 * len(genes), axis=0)
        rows = np.arange(len(genes))
        cand[2 * rows, genes] += step[genes]
        cand[2 * rows + 1, genes] -= step[genes]
        cand = np.clip(cand, -problem.bounds, problem.bounds)
        f = problem.evaluate(cand)
        budget -= len(cand)
        best = int(np.argmin(f))
        if f[best] < fx:
            x, fx, improved = cand[best], float(f[best]), True
        trace.append(fx)
    return x, fx, trace


@register_backend("duckett-ga", config=DuckettGAConfig, needs={"odometry", "scans"})
class DuckettGABackend(Backend):
    """GA-SLAM over odometry correction factors (Duckett, sections III–IV).

    Parameters
    ----------
    config : DuckettGAConfig, optional
    fitness_factory : callable, optional
        ``fitness_factory(log, config) -> fitness``, ``fitness(poses (P, N, 3)) -> F (P,)``,
        lower is better. Defaults to :func:`grid_fitness`, the occupancy-grid fitness of
        section IV.B on the log's scans; tests inject a toy one.
    """

    def __init__(self, config: DuckettGAConfig | None = None,
                 fitness_factory: FitnessFactory | None = None):
        super().__init__(config)
        self.fitness_factory = fitness_factory if fitness_factory is not None else grid_fitness

    def run(self, log: Log, rng: np.random.Generator, progress: Progress | None = None) -> Estimate:
        """Evolve ``generations`` populations (section V) and return the fittest string's
        trajectory; with ``local_refinement``, refine it first (section VI).

        Diagnostics: ``best_fitness``, ``median_fitness``, ``best_so_far`` and
        ``generation_seconds`` per generation (the series of the paper's Fig. 4);
        ``odometry_fitness`` (F of the dead reckoning, scored alongside generation 1 and not
        counted in ``evaluations``); ``final_fitness``; ``evaluations``; ``segments``;
        ``best_chromosome`` (interleaved ``[dd_1, da_1, ...]``); ``config``; and
        ``refinement_fitness`` (after each refinement batch) when refining.
        """
        cfg = self.config
        if len(log) < 2:
            raise NotApplicableError("duckett-ga needs at least two log steps")
        problem = _Problem(log, cfg, self.fitness_factory(log, cfg))
        history, odometry_f = self._evolve(problem, rng, progress)
        best, best_f = history.best, history.best_f
        diagnostics = history.as_dict()
        if cfg.local_refinement:
            best, best_f, trace = refine(problem, best, best_f, cfg, rng)
            diagnostics["refinement_fitness"] = trace
        poses = problem.poses(best)[0]
        diagnostics.update(
            odometry_fitness=odometry_f, final_fitness=best_f, evaluations=problem.evaluations,
            segments=problem.segmentation.count, best_chromosome=best.tolist(),
            config=cfg.model_dump())
        logger.info("duckett-ga: F %.1f (odometry) -> %.1f in %d evaluations",
                    odometry_f, best_f, problem.evaluations)
        return Estimate(trajectory=Trajectory(log.stamps, poses), diagnostics=diagnostics)

    def _evolve(self, problem: _Problem, rng: np.random.Generator,
                progress: Progress | None) -> tuple["_History", float]:
        """The GA proper (section IV.C); returns the history and the dead reckoning's F."""
        cfg = self.config
        population = initial_population(problem.bounds, cfg, rng)
        started = time.perf_counter()
        scored = problem.evaluate(np.vstack([population, np.zeros(problem.bounds.size)]))
        odometry_f, fitness = float(scored[-1]), scored[:-1]
        problem.evaluations -= 1
        history = _History()
        history.record(population, fitness, time.perf_counter() - started)
        for generation in range(1, cfg.generations + 1):
            if generation > 1:
                started = time.perf_counter()
                population = operators.next_generation(
                    population, fitness, problem.bounds, rng, lambda_max=cfg.lambda_max,
                    lambda_min=cfg.lambda_min, crossover_probability=cfg.crossover_probability,
                    mutation_probability=cfg.mutation_probability, elitism=cfg.elitism)
                fitness = problem.evaluate(population)
                history.record(population, fitness, time.perf_counter() - started)
            if progress is not None:
                progress(generation, cfg.generations)
        if history.best is None:
            raise ValueError("the fitness function returned no finite value")
        return history, odometry_f


class _History:
    """Best and median fitness per generation, timings, and the best string seen so far."""

    def __init__(self) -> None:
        self.best_fitness: list[float] = []
        self.median_fitness: list[float] = []
        self.seconds: list[float] = []
        self.best: np.ndarray | None = None
        self.best_f = np.inf

    def record(self, population: np.ndarray, fitness: np.ndarray, seconds: float) -> None:
        i = int(np.argmin(fitness))
        self.best_fitness.append(float(fitness[i]))
        self.median_fitness.append(float(np.median(fitness)))
        self.seconds.append(float(seconds))
        if fitness[i] < self.best_f:
            self.best, self.best_f = population[i].copy(), float(fitness[i])

    def as_dict(self) -> dict:
        return {
            "best_fitness": self.best_fitness,
            "median_fitness": self.median_fitness,
            "generation_seconds": self.seconds,
            "best_so_far": np.minimum.accumulate(self.best_fitness).tolist(),
        }
