"""Settings of the ``pso-ga`` backend.

Defaults follow Omranpour & Shiry, "Reduced Search Space Algorithm for SLAM": local search
(section 3.1, 10 particles, ``c1 = c2 = 2``) and global search (section 3.2; section 4:
population 10, 100 generations, 7 offspring per parent, ``q = 5``, ``Pm = 0.05``,
``Pc = 0.8``, ``W1 = W2 = 0.5``). Values the paper does not give are marked "not in the paper".
"""

from __future__ import annotations

from typing import Literal

from pydantic import Field

from toolkit.backend import BackendConfig


class PsoGaConfig(BackendConfig):
    """PSO local search per step plus a GA global search on loops."""

    # Map (both searches).
    resolution: float = Field(
        0.05, gt=0, description="Obstacle-grid cell size, m (not in the paper).")
    beam_step: int = Field(2, ge=1, description="Use 1 of every beam_step beams.")
    range_cut: float = Field(8.0, gt=0, description="Returns beyond this are ignored, m.")
    # Local search (3.1).
    particles: int = Field(10, ge=1, description="PSO particles m (3.1: 10).")
    iterations: int = Field(15, ge=1, description="PSO iterations n per step (not in the paper).")
    inertia: float = Field(
        0.5, ge=0, lt=1, description="PSO inertia w of Eq. 3 (not in the paper).")
    c1: float = Field(2.0, ge=0, description="Cognitive learning rate of Eq. 3 (3.1: 2).")
    c2: float = Field(2.0, ge=0, description="Social learning rate of Eq. 3 (3.1: 2).")
    max_dx: float | None = Field(
        None, gt=0, description="Half-width of the search cube in x, m. None: derived from the "
        "log as bound_fraction x the median step travel (at least 0.01 m).")
    max_dy: float | None = Field(None, gt=0, description="As max_dx, for y, m.")
    max_dtheta: float | None = Field(
        None, gt=0, description="Half-width in theta, rad. None: bound_fraction x the 95th "
        "percentile of |step rotation|, at least 0.01 rad.")
    bound_fraction: float = Field(
        0.1, gt=0, le=1, description="Odometry-relative size of the derived cube: the simulator's "
        "per-step errors are 1-3 % of the step (not in the paper).")
    local_score: Literal["eq1", "eq2"] = Field(
        "eq1", description="'eq1': minus the occupied cells of the map part with the scan "
        "inserted. 'eq2': mean observations per occupied cell. With map_part 'recent' both "
        "rank candidates alike (Eq. 2 = (S + K) / (N + new) with S, N, K fixed per step).")
    map_part: Literal["recent", "scan_window"] = Field(
        "recent", description="'recent': the map part is every obstacle of the last "
        "map_part_steps scans. 'scan_window': only those inside the candidate scan's bounding "
        "box (the paper's m_t x n_t part, read literally).")
    map_part_steps: int = Field(
        30, ge=1, description="The 'current map part' of Eq. 1-2: obstacles of the last this "
        "many scans (not in the paper).")
    zero_particle: bool = Field(
        True, description="Start particle 0 at the odometry (zero error) so that the search "
        "never scores worse than dead reckoning (not in the paper: all particles random).")
    # Global search (3.2).
    global_search: bool = Field(True, description="Run the GA of section 3.2 on loops.")
    parts: int = Field(10, ge=1, description="L, parts of the window (3.2.1: L << M).")
    window_steps: int = Field(
        400, ge=2, description="Largest M, steps the GA corrects; a loop's window runs from "
        "its old step to now, clipped to this (not in the paper).")
    sigma_fraction: float = Field(
        0.25, gt=0, description="Eq. 5 sigma per axis, as a fraction of the part length M/L "
        "(3.2.1: constant, value not given).")
    max_part_dx: float = Field(0.3, gt=0, description="Error range of a part in x, m.")
    max_part_dy: float = Field(0.3, gt=0, description="Error range of a part in y, m.")
    max_part_dtheta: float = Field(0.08, gt=0, description="Error range of a part in theta, rad.")
    population: int = Field(10, ge=2, description="mu (4: 10).")
    offspring_per_parent: int = Field(7, ge=1, description="lambda / mu (4: 7).")
    generations: int = Field(100, ge=1, description="Maximum generations (4: 100).")
    variance_threshold: float = Field(
        1e-9, ge=0, description="Stop when the variance of the fitness is below this (3.2.8).")
    tournament_size: int = Field(5, ge=1, description="q of the survivor tournaments (4: 5).")
    crossover_probability: float = Field(0.8, ge=0, le=1, description="Pc (4: 0.8).")
    mutation_probability: float = Field(0.05, ge=0, le=1, description="Pm per column (4: 0.05).")
    mutation_scale: float = Field(0.1, gt=0, le=1, description="c of 3.2.6 (0.1).")
    offspring_share: float = Field(
        0.8, ge=0, le=1, description="Share of survivors from the offspring (3.2.7: 80 %).")
    elitism: bool = Field(
        False, description="Keep the best of parents and offspring in every generation (not in "
        "the paper: its survivor selection can lose the current estimate, see docs/pso-ga.md).")
    w1: float = Field(0.5, ge=0, description="W1 of Eq. 7 (4: 0.5).")
    w2: float = Field(0.5, ge=0, description="W2 of Eq. 7 (4: 0.5).")
    combine: Literal["pareto", "weighted_sum"] = Field(
        "pareto", description="Combine Eq. 6 and Eq. 7 by non-dominated ranking (3.2.3) or by "
        "their sum.")
    # Loop detector (3.2).
    loop_min_gap: int = Field(
        60, ge=1, description="The old map: scans at least this many steps back.")
    loop_radius: float = Field(1.5, gt=0, description="Revisit: an old pose within this, m.")
    loop_min_footprint: float = Field(
        0.5, ge=0, le=1, description="Fraction of the scan's hits in coarse (1 m) cells the old "
        "map also covers.")
    loop_max_match: float = Field(
        0.6, ge=0, le=1, description="Loop if at most this fraction of hits land within one cell "
        "of an old obstacle cell.")
    loop_cooldown: int = Field(
        40, ge=0, description="Steps after a global search without a new one.")
    forced_interval: int | None = Field(
        None, ge=1, description="Run the global search with W2 = 0 after this many steps "
        "without a loop (3.2.8); None: never.")
