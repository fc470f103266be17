"""Settings of the ``rbpf`` backend.

Defaults follow the paper (``../shared/papers/rbpf-firefly-gmapping.md``, section IV: 20
particles; firefly ``beta0 = 1``, ``gamma = 1``, ``alpha = 0.001``, 10 iterations) and
gmapping (Grisetti, Stachniss & Burgard, "Improved Techniques for Grid Mapping with
Rao-Blackwellized Particle Filters", IEEE T-RO 23(1), 2007, and its ROS defaults: 5 cm cells,
``sigma = 0.05``, kernel 1, ``lsigma = 0.075``, sampling ranges 1 cm / 0.005 rad, resampling at
``N_eff < N/2``). Values neither gives are marked "not in the paper".
"""

from __future__ import annotations

from typing import Literal

from pydantic import Field, model_validator

from toolkit.backend import BackendConfig


class RbpfConfig(BackendConfig):
    """A gmapping-style Rao-Blackwellized particle filter with particle optimisation."""

    # Particles, proposal and resampling.
    particles: int = Field(20, ge=1, description="Number of particles N (paper, IV: 20).")
    proposal: Literal["improved", "odometry"] = Field(
        "improved", description="'improved': Grisetti et al. 2007's proposal (scan match around "
        "the odometry prediction, sample from a Gaussian fitted to K points around the match). "
        "'odometry': plain SIR with the odometry motion model.")
    resampling: Literal["systematic", "stratified", "multinomial", "residual"] = Field(
        "systematic", description="Resampling scheme (gmapping: systematic).")
    resample_threshold: float = Field(
        0.5, ge=0, le=1, description="Resample when N_eff < threshold x N (gmapping: 0.5).")
    linear_update: float = Field(
        0.0, ge=0, description="Process a scan only after this much travel, m (gmapping 1.0; "
        "0: every scan, as the gmapping targets were run).")
    angular_update: float = Field(
        0.0, ge=0, description="... or this much rotation, rad (gmapping 0.5; 0: every scan).")
    # Motion model (Thrun, Burgard & Fox, Probabilistic Robotics, Table 5.6).
    motion_model: Literal["odometry", "three-wheeled"] = Field(
        "odometry", description="'odometry': rotation-translation-rotation with alpha1..4. "
        "'three-wheeled': arc of a steered front wheel (ga-ann paper, 2.3), simulated data.")
    alpha1: float = Field(0.05, ge=0, description="Rotation noise from rotation, rad²/rad².")
    alpha2: float = Field(0.01, ge=0, description="Rotation noise from translation, rad²/m².")
    alpha3: float = Field(0.02, ge=0, description="Translation noise from translation, m²/m².")
    alpha4: float = Field(0.005, ge=0, description="Translation noise from rotation, m²/rad².")
    wheel_distance: float = Field(
        0.15, gt=0, description="Three-wheeled model: front-to-rear wheel distance d, m (2.3).")
    # Map.
    resolution: float = Field(0.05, gt=0, description="Cell size, m (gmapping delta 0.05).")
    tile_size: Literal[16, 32, 64] = Field(
        32, description="Copy-on-write tile side, cells (not in the paper).")
    max_range: float = Field(
        20.0, gt=0, description="Beams are used (mapping and likelihood) up to this range, m; "
        "longer beams and no-returns mark free space up to it (gmapping maxUrange).")
    hit_means: bool = Field(
        True, description="Cells keep the mean of their hit points and the likelihood (and "
        "the correlative seed) measures to it, as gmapping's PointAccumulator / cell.mean() "
        "does; False: to the cell centre.")
    l_occ: float = Field(0.85, description="Log-odds added to a hit's end cell.")
    l_free: float = Field(
        -0.1, description="Log-odds added to traversed cells. With l_occ = 0.85, a cell is "
        "occupied (log-odds > 0) once more than 10.5 % of the beams that reach it end there: "
        "gmapping's fullnessThreshold of 0.1 on the hit frequency (-0.4 needs 32 %).")
    l_clamp: float = Field(5.0, gt=0, description="Log-odds are clamped to [-l_clamp, l_clamp].")
    # Likelihood (gmapping's beam end point model with a local search).
    sigma: float = Field(
        0.075, gt=0, description="Std of the end point distance in the weight, m (lsigma).")
    kernel: int = Field(
        1, ge=0, le=5, description="Search half-width for the nearest occupied cell, cells.")
    unmatched_d2: float | None = Field(
        0.5, gt=0, description="Squared distance charged to a beam with no occupied cell in "
        "its window, m²: gmapping's nullLikelihood of -0.5 per lsigma (likelihoodAndScore), "
        "so a particle whose map leaves beams unexplained loses weight fast. None: the worst "
        "in-window distance 2 ((kernel + 1/2) resolution)², a truncated field (before).")
    free_check: bool = Field(
        False, description="A beam's occupied cell also needs the cell one step back along "
        "the beam not to be occupied (Grisetti et al.'s test). gmapping's code computes that "
        "cell's offset with world2map() on a relative vector, which adds half the map's size, "
        "so the test looks far from the beam and rarely applies; False leaves it out.")
    observation_gain: float | None = Field(
        3.0, gt=0, description="gmapping's ogain: log weights are scaled by 2 sigma / "
        "(observation_gain N) before normalisation (filter.weight_gain), which smooths them "
        "as gmapping does so that N_eff stays high and particles survive until a loop closes. "
        "None: untempered weights, which made the filter resample at 97 % of the steps "
        "(intel, 30 particles: mean N_eff 3.7, ATE 3.15 m, against 22.9 and 0.103 m). "
        "Used with the improved proposal only; plain SIR weights are untempered.")
    beam_step: int = Field(1, ge=1, description="Use 1 of every beam_step beams (lskip + 1).")
    likelihood_gain: float = Field(
        1.0, gt=0, description="Log-likelihoods are multiplied by this before weighting (a "
        "tempering; 1: none; not in the paper).")
    # Scan matching of the improved proposal (gmapping's hill climbing).
    match_score: Literal["distance", "gmapping"] = Field(
        "distance", description="What hill climbing maximises: 'distance', minus the sum of "
        "d² capped at the worst in-window distance (the likelihood field of the weights, "
        "truncated to the window); 'gmapping', its code's ScanMatcher::score, the sum over "
        "beams with an occupied cell in their window of exp(-d² / match_sigma), nearly a count "
        "of matched beams. 'distance' measured better (docs/rbpf.md: simulated loop 0.04 / "
        "0.10 m against 0.11 / 0.18; aces 0.52 / 0.34 against 2.08 / 0.33).")
    match_sigma: float = Field(
        0.05, gt=0, description="gmapping's sigma in exp(-d² / sigma) of the match score, m².")
    match_poll: Literal["best", "first"] = Field(
        "best", description="Hill climbing takes the best of the six moves that improves "
        "('best', gmapping's ScanMatcher::optimize) or the first, polling from the last "
        "successful move ('first', before: fewer evaluations, but it slides along corridors).")
    match_start: Literal["prediction", "sample"] = Field(
        "sample", description="Hill climbing starts at a motion-model sample (gmapping's "
        "code; the default) or at the odometry prediction x ⊕ u, either corrected by "
        "seed_search. Session 5's climber (match_poll 'first', free-cell test) needed the "
        "correlative seed and 'prediction' (30 particles, seed 0: aces 0.69 m against 3.1 m "
        "for 'sample'); with gmapping's climbing, 'sample' without a seed is best "
        "(docs/rbpf.md).")
    seed_search: Literal["correlative", "gated", "none"] = Field(
        "none", description="'correlative': before hill climbing, one correlative "
        "search (Olson 2009, toolkit.scanmatch) of the scan against the occupied cells of the "
        "best particle's map around its odometry prediction; every particle's hill climbing "
        "then starts from its own start composed with that correction. Robust to odometry "
        "errors far outside the hill climber's basin (aces: up to 14 deg and 0.38 m per step; "
        "not in the paper), but it moves all particles together, and where it is wrong the "
        "whole set goes wrong (session 5: intel 0.10 / 4.52 / 0.65 m over seeds). 'none' (the "
        "default): start at the start pose (gmapping). 'gated': run the search, but apply "
        "its correction only where the odometry is grossly wrong, its Mahalanobis distance "
        "under the motion model's covariance above seed_gate (not in the paper).")
    seed_gate: float = Field(
        16.3, gt=0, description="seed_search 'gated': squared Mahalanobis distance of the "
        "correction above which it is applied (16.3: the 99.9 % point of chi-square with 3 "
        "dof; not in the paper).")
    seed_window_xy: float = Field(
        0.4, ge=0, description="Correlative search half-width in x and y, m (not in the paper).")
    seed_window_theta: float = Field(
        0.3, ge=0, description="Correlative search half-width in theta, rad (not in the paper).")
    seed_theta_step: float | None = Field(
        None, gt=0, description="Correlative search step in theta, rad; None: the matcher's "
        "resolution / longest range. 0.01 is 30 % faster but lost accuracy (fr101 0.062 m "
        "against 0.049 m, aces 4.2 m against 0.69 m; not in the paper).")
    coarse_kernel: int = Field(
        0, ge=0, le=8, description="Kernel of a first, coarse hill-climbing pass (steps x2, "
        "2 halvings) that widens the basin of the match; 0: no coarse pass. It was needed "
        "without seed_search (3: fr101 0.054 m) and costs 3x the fine pass; with the "
        "correlative seed it is not (not in the paper).")
    match_prior: bool = Field(
        False, description="Hill climbing maximises p(z | m, x) p(x | x', u) (the mode of the "
        "improved proposal's target, the odometry model as a Gaussian around the prediction) "
        "instead of p(z | m, x) alone (gmapping), so that it does not slide along corridors "
        "where the scan does not constrain the pose. Off: with the default alphas (1 cm floor on turns in place) it made aces worse, 6.97 m against 4.2 m (30 particles, seed 0; not in the paper).")
    match_step_xy: float = Field(0.05, gt=0, description="Initial hill-climbing step, m.")
    match_step_theta: float = Field(0.05, gt=0, description="Initial hill-climbing step, rad.")
    match_refinements: int = Field(
        5, ge=0, description="Step halvings before hill climbing stops (iterations).")
    sample_range_xy: float = Field(0.01, ge=0, description="K-point grid half-width, m.")
    sample_range_theta: float = Field(0.005, ge=0, description="K-point grid half-width, rad.")
    motion_in_weight: bool = Field(
        False, description="The K points' tau_j = p(z | m, x_j) p(x_j | x', u) of Eq. 16-18 "
        "(Grisetti et al.) include the motion model (True), or only the scan likelihood "
        "(False, the default): gmapping's code, whose scanMatch() adds the likelihood at the "
        "match (likelihoodAndScore's l) to the weight, so that the motion model enters only "
        "through the sample the climb starts from. False gave the lower best-optimiser ATE on "
        "five shared logs of six (level on freiburg-101) and keeps freiburg-079 without the "
        "gated seed (docs/rbpf.md, session 8 sweep).")
    min_match_fraction: float = Field(
        0.3, ge=0, le=1, description="A match with fewer matched beams falls back to the motion "
        "model (not in the paper).")
    # Particle optimisation.
    optimiser: Literal["none", "firefly", "gradient-descent", "ant-colony"] = Field(
        "firefly", description="Particle optimisation after weighting (the paper's switch).")
    iterations: int = Field(
        10, ge=1, description="Firefly iterations (IV: 10); sets every optimiser's budget.")
    beta0: float = Field(1.0, ge=0, description="Firefly maximum attraction (Eq. 8; IV: 1).")
    gamma: float = Field(1.0, ge=0, description="Firefly absorption coefficient (Eq. 8; IV: 1).")
    alpha: float = Field(0.001, ge=0, description="Firefly step factor (Eq. 9; IV: 0.001).")
    gd_step_xy: float = Field(
        0.01, gt=0, description="Gradient descent: first step length, m; halved on every "
        "step that does not lower the cost (not in the paper).")
    gd_step_theta: float = Field(
        0.005, gt=0, description="Gradient descent: the step length in theta that counts as "
        "gd_step_xy (the metric of the step), rad (not in the paper).")
    gd_delta: float = Field(
        0.002, gt=0, description="Forward-difference step, m (theta: scaled likewise; not in "
        "the paper).")
    aco_q: float = Field(
        0.1, gt=0, description="ACO_R locality q (Socha & Dorigo 2008, Eq. 9; not in the paper).")
    aco_xi: float = Field(
        0.85, gt=0, description="ACO_R pheromone evaporation xi (Eq. 10; not in the paper).")
    overlap_radius: int = Field(
        10, ge=1, description="Overlap measure: distances are capped at this many cells.")

    @model_validator(mode="after")
    def _prior_needs_distance_score(self) -> "RbpfConfig":
        if self.match_prior and self.match_score != "distance":
            raise ValueError("match_prior: true needs match_score: distance (gmapping's score "
                             "is not a log-likelihood, so a Gaussian prior has no scale there)")
        return self
