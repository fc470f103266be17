"""One step of the Rao-Blackwellized particle filter: proposal, weights, optimiser, map, resampling.

Section III.A of the paper (sampling, importance weighting, resampling, map estimation) in
gmapping's form (Grisetti, Stachniss & Burgard, IEEE T-RO 23(1), 2007):

* proposal ``odometry``: ``x_t ~ p(x_t | x_{t-1}, u_t)`` and ``w_t = w_{t-1} p(z_t | m, x_t)``;
* proposal ``improved`` (section IV of Grisetti et al.): from the odometry prediction (or a
  motion-model sample, ``match_start``), hill-climb scan matching against the particle's own
  map to ``x_hat`` (with ``coarse_kernel``, a coarse pass with a wide search kernel first);
  evaluate ``K = 27`` points ``x_j`` on a grid around it, ``tau_j = p(z | m, x_j)`` as
  gmapping's code weights (times the motion factor ``p(x_j | x_{t-1}, u)`` of Grisetti et
  al.'s Eq. 16 with ``motion_in_weight=True``); sample from
  ``N(mu, Sigma)`` with ``mu = sum tau_j x_j / eta``, ``Sigma = sum tau_j (x_j - mu)(x_j -
  mu)^T / eta`` (Eq. 16-17), and weight by ``eta = sum_j tau_j`` (Eq. 18, times the grid cell
  volume so that a failed match falling back to the motion model is on the same scale);
* then the particle optimiser (:mod:`backends.rbpf.optimisers`), the map update of every
  particle at its pose, and selective resampling (``N_eff < threshold N``, section V) on
  the weights smoothed as gmapping smooths them (:func:`weight_gain`).
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field

import numpy as np

from backends.rbpf import motion, optimisers
from backends.rbpf.config import RbpfConfig
from backends.rbpf.likelihood import ScanModel
from backends.rbpf.maps import TileMaps
from toolkit.resampling import lineage as trace_lineage
from toolkit.resampling import normalise_log_weights, selective_resample
from toolkit import se2
from toolkit.scanmatch import ScanMatchConfig, ScanMatcher

#: Offsets of the K-point grid, in units of the sample ranges: 3 x 3 x 3 = 27 points.
_GRID = np.stack(np.meshgrid(*([np.array([-1.0, 0.0, 1.0])] * 3), indexing="ij"),
                 axis=-1).reshape(-1, 3)


@dataclass
class Diagnostics:
    """Per processed step series (JSON-ready lists)."""

    steps: list[int] = field(default_factory=list)
    n_eff: list[float] = field(default_factory=list)
    distinct: list[int] = field(default_factory=list)
    resampled: list[bool] = field(default_factory=list)
    overlap: list[float] = field(default_factory=list)
    seconds: list[float] = field(default_factory=list)
    matched_fraction: list[float] = field(default_factory=list)
    evaluations: list[int] = field(default_factory=list)
    match_evaluations: list[int] = field(default_factory=list)


def scan_beams(ranges: np.ndarray, angles: np.ndarray, sensor_max: float,
               config: RbpfConfig) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Mapping rays and likelihood points of one scan.

    Parameters
    ----------
    ranges, angles : ndarray, shape (B,)
        Metres and radians (robot frame).
    sensor_max : float
        The log's no-return range, m.
    config : RbpfConfig

    Returns
    -------
    local : ndarray, shape (B', 2)
        Ray end points in the robot frame, cut at ``config.max_range`` (B' drops readings
        under 5 cm).
    hit : ndarray of bool, shape (B',)
        Whether each ray ends on an obstacle.
    points : ndarray, shape (M, 2)
        Hits used by the likelihood (every ``beam_step``-th beam).
    """
    keep = ranges > 0.05
    r, a = ranges[keep], angles[keep]
    hit = (r < sensor_max) & (r < config.max_range)
    cut = np.minimum(r, config.max_range)
    local = np.column_stack([cut * np.cos(a), cut * np.sin(a)])
    every = np.zeros(len(ranges), bool)
    every[::config.beam_step] = True
    points = local[hit & every[keep]]
    return local, hit, points


def scan_model(points: np.ndarray, maps: TileMaps, config: RbpfConfig) -> ScanModel:
    """The :class:`ScanModel` of one scan's likelihood hits (M, 2), with the config's model."""
    return ScanModel(points, maps, config.sigma, config.kernel, config.unmatched_d2,
                     config.free_check, config.match_score, config.match_sigma,
                     config.match_poll == "best")


def odometry_covariance(increment: np.ndarray, alphas: tuple[float, float, float, float]
                        ) -> np.ndarray:
    """Odometry error covariance (3, 3) in the predicted robot frame: ``diag(var_trans,
    trans² var_rot1, var_rot1 + var_rot2)`` of Thrun et al.'s model (Table 5.6) plus
    :data:`motion.VARIANCE_FLOOR`."""
    parts = motion.decompose(increment)
    var = motion.variances(parts, alphas)
    return np.diag([var[1], parts[1] ** 2 * var[0], var[0] + var[2]] + motion.VARIANCE_FLOOR)


def fuse_correction(correction: np.ndarray, covariance: np.ndarray, heading: float,
                    increment: np.ndarray, alphas: tuple[float, float, float, float]
                    ) -> np.ndarray:
    """The correction of the odometry prediction after fusing the match with the odometry.

    Product of two Gaussians in the predicted robot frame: the prior ``N(0, S_o)`` of the
    odometry error and the match ``N(c, S_m)``; its mean is ``S_o (S_o + S_m)^-1 c``.
    ``S_m`` is the correlative search's covariance (world frame, rotated by ``-heading``),
    ``S_o`` the odometry model's noise (Thrun et al., Table 5.6) as ``diag(var_trans,
    trans² var_rot1, var_rot1 + var_rot2)`` plus :data:`motion.VARIANCE_FLOOR`.

    Parameters
    ----------
    correction : ndarray, shape (3,)
        ``c``: the match relative to the prediction, robot frame.
    covariance : ndarray, shape (3, 3)
        The match's covariance, world frame.
    heading : float
        Predicted heading, rad.
    increment : ndarray, shape (3,)
    alphas : tuple of 4 floats

    Returns
    -------
    ndarray, shape (3,)
    """
    prior = odometry_covariance(increment, alphas)
    c, s = np.cos(heading), np.sin(heading)
    rot = np.array([[c, s, 0.0], [-s, c, 0.0], [0.0, 0.0, 1.0]])  # world -> robot
    match = rot @ covariance @ rot.T
    return prior @ np.linalg.solve(prior + match, np.asarray(correction, dtype=float))


def weight_gain(config: RbpfConfig) -> float:
    """The factor on the log weights before normalisation and resampling.

    gmapping (``GridSlamProcessor::normalize``) weights particle ``i`` by
    ``exp(g (l_i - l_max))`` with ``g = 1 / (ogain N)`` on its scan log-likelihood
    ``l = -sum d² / lsigma``, which is ``2 sigma`` times ours (``-sum d² / (2 sigma²)``, with
    ``sigma = lsigma``). So the factor is ``2 sigma / (ogain N)``; 1 with
    ``observation_gain = None`` (untempered weights) and for plain SIR (``proposal =
    "odometry"``): its particles are raw motion-model samples, and weights that flat could
    not tell them apart (a simulated loop: ATE 0.88 m against 0.20 m for dead reckoning).
    """
    if config.observation_gain is None or config.proposal == "odometry":
        return 1.0
    return 2.0 * config.sigma / (config.observation_gain * config.particles)


class ParticleFilter:
    """The particle set (poses, log weights, tile maps) and its per-scan update.

    Parameters
    ----------
    config : RbpfConfig
    initial_pose : ndarray, shape (3,)
    rng : numpy.random.Generator
    """

    def __init__(self, config: RbpfConfig, initial_pose: np.ndarray, rng: np.random.Generator):
        self.config, self.rng = config, rng
        n = config.particles
        self.poses = np.tile(np.asarray(initial_pose, dtype=float), (n, 1))
        self.log_weights = np.zeros(n)
        self.maps = TileMaps(n, config.resolution, config.tile_size, config.l_occ,
                             config.l_free, config.l_clamp, hit_means=config.hit_means)
        self.alphas = (config.alpha1, config.alpha2, config.alpha3, config.alpha4)
        self.history: list[np.ndarray] = []
        self.parents: list[np.ndarray] = []
        self.diagnostics = Diagnostics()
        self.seed_evaluations = 0
        self.gated_corrections = 0

    def first_scan(self, local: np.ndarray, hit: np.ndarray) -> None:
        """Map the first scan from the initial pose (no weighting)."""
        self.maps.integrate(self.poses, local, hit)
        self._record(np.arange(self.config.particles))

    def _record(self, parents: np.ndarray) -> None:
        self.history.append(self.poses.copy())
        self.parents.append(np.asarray(parents, dtype=np.int64))

    def sample_motion(self, increment: np.ndarray) -> np.ndarray:
        """Motion-model samples from every particle, shape (N, 3)."""
        if self.config.motion_model == "three-wheeled":
            return motion.sample_three_wheeled(self.poses, increment, self.alphas,
                                               self.config.wheel_distance, self.rng)
        return motion.sample_odometry(self.poses, increment, self.alphas, self.rng)

    def correlative_correction(self, model: ScanModel, increment: np.ndarray
                               ) -> np.ndarray | None:
        """Correction ``c`` (3,) of the odometry prediction by one correlative search.

        The best particle's prediction ``x_b ⊕ u`` is the guess; the reference is the centres
        of the occupied cells of its map within ``max_range`` of it; the search
        (:class:`toolkit.scanmatch.ScanMatcher`, no ICP) covers ``seed_window_xy`` and
        ``seed_window_theta``. ``c = (x_b ⊕ u)^-1 ⊕ x_match``, in the robot frame, so that
        ``x ⊕ c`` corrects any particle's start ``x``, fused with the odometry prior
        (:func:`fuse_correction`) so that directions the scan does not constrain (along a
        corridor) keep the odometry; None when the match fails.
        """
        c = self.config
        best = self.best()
        guess = se2.compose(self.poses[best], increment)
        reference = self.maps.occupied_points(best, guess[:2], c.max_range)
        config = ScanMatchConfig(window_xy=c.seed_window_xy, window_theta=c.seed_window_theta,
                                 resolution=c.resolution, icp="none", max_range=c.max_range,
                                 coarse_factor=6, theta_step=c.seed_theta_step)
        if len(reference) < config.min_points or len(model) < config.min_points:
            return None
        points = np.column_stack([model.bx, model.by])
        result = ScanMatcher(reference, config).match(points, guess)
        self.seed_evaluations += 1
        if not result.ok:
            return None
        return fuse_correction(se2.between(guess, result.pose), result.covariance, guess[2],
                               increment, self.alphas)

    def _gross(self, correction: np.ndarray, increment: np.ndarray) -> bool:
        """Whether a correction (3,) of the odometry prediction is beyond ``seed_gate`` in
        squared Mahalanobis distance under the motion model (:func:`odometry_covariance`)."""
        covariance = odometry_covariance(increment, self.alphas)
        return float(correction @ np.linalg.solve(covariance, correction)) > self.config.seed_gate

    def improved_proposal(self, model: ScanModel, start: np.ndarray,
                          increment: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Grisetti et al.'s proposal for every particle (Eq. 16-18).

        ``start`` holds the motion-model samples: the fallback where a match fails, and the
        hill-climbing start with ``match_start="sample"``.

        Returns
        -------
        poses : ndarray, shape (N, 3)
        log_eta : ndarray, shape (N,)
            Log weight increments.
        matched : ndarray of bool, shape (N,)
            False where the match was poor and the motion-model sample was kept.
        """
        c, n = self.config, len(start)
        gain = c.likelihood_gain
        seed = start if c.match_start == "sample" else motion.compose_parts(
            self.poses, motion.decompose(increment))
        if c.seed_search != "none":
            correction = self.correlative_correction(model, increment)
            gated = c.seed_search == "gated"
            if correction is not None and (not gated or self._gross(correction, increment)):
                seed, start = se2.compose(seed, correction), se2.compose(start, correction)
                self.gated_corrections += gated
        if c.coarse_kernel > 0:
            seed, _, _ = model.hill_climb(seed, 2 * c.match_step_xy, 2 * c.match_step_theta, 2,
                                          kernel=c.coarse_kernel)
        centres = variance = None
        if c.match_prior:
            centres = motion.compose_parts(self.poses, motion.decompose(increment))
            variance = np.diag(odometry_covariance(increment, self.alphas)) / c.likelihood_gain
        matched_pose, _, hits = model.hill_climb(seed, c.match_step_xy, c.match_step_theta,
                                                 c.match_refinements, centres=centres,
                                                 prior_variance=variance)
        ok = hits >= c.min_match_fraction * max(len(model), 1)
        spacing = np.array([c.sample_range_xy, c.sample_range_xy, c.sample_range_theta])
        offsets = _GRID * spacing
        cand = (matched_pose[:, None, :] + offsets[None]).reshape(-1, 3)
        owners = np.repeat(np.arange(n), len(offsets))
        ll, _ = model.log_likelihood(cand, owners)
        tau = gain * ll
        if c.motion_in_weight:
            prev = np.repeat(self.poses, len(offsets), axis=0)
            tau = tau + motion.log_likelihood_odometry(cand, prev, increment, self.alphas)
        tau = tau.reshape(n, -1)
        top = tau.max(axis=1, keepdims=True)
        w = np.exp(tau - top)
        eta = w.sum(axis=1)
        volume = np.prod(spacing[spacing > 0]) if np.any(spacing > 0) else 1.0
        log_eta = top[:, 0] + np.log(eta) + np.log(volume)
        w /= eta[:, None]
        mu_off = np.einsum("nk,kd->nd", w, offsets)
        dev = offsets[None] - mu_off[:, None]
        cov = np.einsum("nk,nkd,nke->nde", w, dev, dev) + np.diag(1e-12 + (spacing / 1e3) ** 2)
        chol = np.linalg.cholesky(cov)
        draw = np.einsum("nde,ne->nd", chol, self.rng.standard_normal((n, 3)))
        poses = np.where(ok[:, None], matched_pose + mu_off + draw, start)
        if not ok.all():
            failed = np.flatnonzero(~ok)
            log_eta[failed] = gain * model.log_likelihood(start[failed], failed)[0]
        return poses, log_eta, ok

    def optimise(self, model: ScanModel, swarm: optimisers.Swarm) -> optimisers.Swarm:
        """Apply the configured particle optimiser (same budget for all three)."""
        c = self.config
        gain = c.likelihood_gain

        def score(poses: np.ndarray, owners: np.ndarray) -> np.ndarray:
            return gain * model.log_likelihood(poses, owners)[0]

        budget = optimisers.evaluation_budget(len(swarm.poses), c.iterations)
        if c.optimiser == "firefly":
            return optimisers.firefly(swarm, score, self.rng, c.iterations, c.beta0, c.gamma,
                                      c.alpha)
        if c.optimiser == "gradient-descent":
            return optimisers.gradient_descent(swarm, score, budget, c.gd_step_xy,
                                               c.gd_step_theta / c.gd_step_xy, c.gd_delta)
        if c.optimiser == "ant-colony":
            return optimisers.ant_colony(swarm, score, self.rng, budget, c.aco_q, c.aco_xi)
        return swarm

    def update(self, k: int, increment: np.ndarray, local: np.ndarray, hit: np.ndarray,
               points: np.ndarray) -> None:
        """Process the scan of log step ``k`` after the odometry ``increment`` since the last."""
        started = time.perf_counter()
        c, n = self.config, self.config.particles
        model = scan_model(points, self.maps, c)
        start = self.sample_motion(increment)
        if c.proposal == "improved" and len(points):
            poses, log_inc, ok = self.improved_proposal(model, start, increment)
        else:
            poses, ok = start, np.zeros(n, bool)
            log_inc = c.likelihood_gain * model.log_likelihood(poses, np.arange(n))[0]
        ll = c.likelihood_gain * model.log_likelihood(poses, np.arange(n))[0]
        evaluations_before = model.evaluations
        swarm = optimisers.Swarm(poses.copy(), self.log_weights + log_inc, ll)
        if len(points) and c.optimiser != "none":
            swarm = self.optimise(model, swarm)
        self.poses, log_w = swarm.poses, swarm.log_weights - swarm.log_weights.max()
        best = int(np.argmax(log_w))
        overlap = model.overlap(self.poses[best], best, c.overlap_radius) if len(points) else 0.0
        self.maps.integrate(self.poses, local, hit)
        weights = normalise_log_weights(log_w * weight_gain(c))
        indices, n_eff = selective_resample(weights, self.rng, c.resample_threshold,
                                            c.resampling)
        if indices is None:
            self.log_weights, parents = log_w, np.arange(n)
        else:
            self.poses, self.log_weights, parents = self.poses[indices], np.zeros(n), indices
            self.maps.resample(indices)
        self._record(parents)
        d = self.diagnostics
        d.steps.append(int(k))
        d.n_eff.append(n_eff)
        d.distinct.append(int(len(np.unique(parents))))
        d.resampled.append(indices is not None)
        d.overlap.append(overlap)
        d.matched_fraction.append(float(ok.mean()))
        d.evaluations.append(int(model.evaluations - evaluations_before))
        d.match_evaluations.append(model.match_evaluations)
        d.seconds.append(time.perf_counter() - started)

    def best(self) -> int:
        """Index of the highest-weight particle now."""
        return int(np.argmax(self.log_weights))

    def lineage(self, particle: int) -> np.ndarray:
        """Poses of ``particle``'s ancestors at every processed step, shape (P, 3)."""
        return trace_lineage(self.history, self.parents, particle)
