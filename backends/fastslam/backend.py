"""The ``fastslam`` backend: FastSLAM 1.0 (and 2.0) with point landmarks.

Per step (Montemerlo et al., AAAI 2002, Table 1; IJCAI 2003 for 2.0): sample every particle's
pose — from the odometry motion model (1.0), or from the Gaussian that also takes the step's
observations in (2.0); per observation and particle, pick the most likely landmark inside the
χ² gate (or the one with the observation's id), weight by its likelihood and update its 2x2
EKF, or start a new landmark; count negative evidence; resample by N_eff. The output
trajectory is the path of the final best particle (the full-path posterior's best sample).
"""

from __future__ import annotations

import math

import numpy as np

from backends.fastslam.association import Pairing, pair_observation
from backends.fastslam.config import FastSlamConfig
from backends.fastslam.particles import LandmarkParticles
from toolkit import resampling, se2
from toolkit.backend import Estimate, OnlineBackend
from toolkit.landmarks import association, model
from toolkit.landmarks.inputs import landmark_inputs
from toolkit.registry import register_backend
from toolkit.types import Log, Trajectory


@register_backend("fastslam", config=FastSlamConfig, needs={"odometry"})
class FastSlamBackend(OnlineBackend):
    """FastSLAM 1.0 / 2.0 on point landmarks from the log or extracted from its scans."""

    config: FastSlamConfig

    def start(self, log: Log, rng: np.random.Generator) -> np.ndarray:
        cfg = self.config
        inputs = landmark_inputs(log, cfg, "fastslam")
        self._obs, self._cov_u = inputs.observations, inputs.odometry_covariance
        self._fov = inputs.field_of_view
        self._rng = rng
        self._p = LandmarkParticles(cfg.particles, log.initial_pose)
        self._gate = association.gate(cfg.gate_probability)
        self._new_gate = association.gate(cfg.new_landmark_probability)
        self._stats = dict(n_eff=[], resamplings=0, removed=0, new=0, paired=0)
        #: poses of the particles at the end of each step, and the particle each came from
        self._ancestors = [self._observe(0)]
        self._history = [self._p.poses.copy()]
        return self._p.poses[0].copy()

    def step(self, k: int, log: Log) -> np.ndarray:
        u, cov = log.odometry[k - 1], self._cov_u[k - 1]
        p = self._p
        if self.config.version == 2 and len(self._obs.at_step(k)):
            self._sample_fastslam2(k, u, cov)
        else:
            noise = self._rng.standard_normal((len(p), 3)) @ np.linalg.cholesky(cov).T
            p.poses = se2.compose(p.poses, u + noise)
        self._ancestors.append(self._observe(k))
        self._history.append(p.poses.copy())
        return p.poses[int(np.argmax(p.log_w))].copy()

    def _observations(self, k: int) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        idx = self._obs.at_step(k)
        z = np.stack([self._obs.ranges[idx], self._obs.bearings[idx]], axis=-1)
        r = self.config.measurement_noise_scale * self._obs.covariance[idx]
        return z, r, self._obs.ids[idx]

    def _pair(self, z: np.ndarray, r: np.ndarray, landmark_id: int, poses=None) -> Pairing:
        return pair_observation(self._p, z, r, landmark_id, self.config.association == "known",
                                self._gate, self._new_gate, poses)

    def _observe(self, k: int) -> np.ndarray:
        """Weight, update and extend every particle's map with the observations of step ``k``,
        then resample; return the ancestor of every particle, shape (N,)."""
        z_all, r_all, ids = self._observations(k)
        p = self._p
        if not len(z_all):
            return np.arange(len(p))
        evidence = self.config.remove_unreliable and self.config.association != "known"
        seen = np.zeros(p.used.shape, dtype=bool)
        in_view = self._fov.contains(model.observe(p.poses, p.mu).reshape(-1, 2)).reshape(
            p.used.shape) & p.used if evidence else None
        for z, r, lid in zip(z_all, r_all, ids):
            pr = self._pair(z, r, int(lid))
            if self.config.version == 1:
                p.log_w += pr.log_likelihood
            rows = np.flatnonzero(pr.cols >= 0)
            cols = pr.cols[rows]
            p.ekf_update(rows, cols, pr.nu[rows], pr.h_lm[rows], pr.s_lm[rows])
            seen[rows, cols] = True
            p.add(np.flatnonzero(pr.new), z, r, int(lid), self.config.initial_quality)
            if seen.shape != p.used.shape:  # slots grew
                grown = ((0, 0), (0, p.used.shape[1] - seen.shape[1]))
                seen = np.pad(seen, grown)
                in_view = np.pad(in_view, grown) if evidence else None
            self._stats["paired"] += len(rows)
            self._stats["new"] += int(pr.new.sum())
        if evidence:
            p.quality -= self.config.miss_penalty * (in_view & ~seen)
            self._stats["removed"] += p.remove_below(0.0)
        return self._resample()

    def _sample_fastslam2(self, k: int, u: np.ndarray, cov: np.ndarray) -> None:
        """FastSLAM 2.0 proposal (IJCAI 2003, Eq. 12-15 and 18-20), observation by observation:
        ``Σ ← (Gᵀ Q⁻¹ G + Σ⁻¹)⁻¹``, ``μ ← μ + Σ Gᵀ Q⁻¹ ν`` with ``Q = R + H Σ_m Hᵀ``; the weight
        is ``N(ν; 0, G Σ Gᵀ + Q)``; then one sample ``x ~ N(μ, Σ)``."""
        p = self._p
        mean = se2.compose(p.poses, u)
        c, s = np.cos(p.poses[:, 2]), np.sin(p.poses[:, 2])
        v = np.zeros((len(p), 3, 3))  # d(x ⊕ u)/du of every particle (model.motion_jacobians)
        v[:, 0, 0], v[:, 0, 1], v[:, 1, 0], v[:, 1, 1], v[:, 2, 2] = c, -s, s, c, 1.0
        sig = v @ cov @ np.swapaxes(v, 1, 2)
        z_all, r_all, ids = self._observations(k)
        for z, r, lid in zip(z_all, r_all, ids):
            pr = self._pair(z, r, int(lid), poses=mean)
            rows = np.flatnonzero(pr.cols >= 0)
            p.log_w[pr.cols < 0] += pr.log_likelihood[pr.cols < 0]
            if not len(rows):
                continue
            g, q, nu = pr.h_pose[rows], pr.s_lm[rows], pr.nu[rows]
            l_cov = g @ sig[rows] @ np.swapaxes(g, 1, 2) + q
            p.log_w[rows] += _log_normal(nu, l_cov)
            q_inv = np.linalg.inv(q)
            new_sig = np.linalg.inv(np.swapaxes(g, 1, 2) @ q_inv @ g + np.linalg.inv(sig[rows]))
            step = np.einsum("kij,kj->ki", new_sig @ np.swapaxes(g, 1, 2) @ q_inv, nu)
            mean[rows] = mean[rows] + step
            mean[rows, 2] = se2.wrap_angle(mean[rows, 2])
            sig[rows] = 0.5 * (new_sig + np.swapaxes(new_sig, 1, 2))
        chol = np.linalg.cholesky(sig + 1e-12 * np.eye(3))
        p.poses = mean + np.einsum("nij,nj->ni", chol, self._rng.standard_normal((len(p), 3)))
        p.poses[:, 2] = se2.wrap_angle(p.poses[:, 2])

    def _resample(self) -> np.ndarray:
        p = self._p
        w = resampling.normalise_log_weights(p.log_w)
        ancestors, n_eff = resampling.selective_resample(
            w, self._rng, self.config.resample_threshold, self.config.resampling)
        self._stats["n_eff"].append(n_eff)
        if ancestors is None:
            p.log_w = np.log(np.maximum(w, 1e-300))
            return np.arange(len(p))
        p.resample(ancestors)
        self._stats["resamplings"] += 1
        return ancestors

    def finish(self, log: Log, trajectory: Trajectory) -> Estimate:
        p = self._p
        best = int(np.argmax(p.log_w))
        path = resampling.lineage(self._history, self._ancestors, best)
        s = self._stats
        diagnostics = {
            "n_eff": [round(x, 2) for x in s["n_eff"]],
            "mean_n_eff": float(np.mean(s["n_eff"])) if s["n_eff"] else None,
            "resamplings": s["resamplings"], "landmarks": int(p.used[best].sum()),
            "mean_landmarks": float(p.counts().mean()), "new": s["new"],
            "removed": s["removed"], "paired": s["paired"],
        }
        return Estimate(trajectory=Trajectory(log.stamps, path),
                        landmarks=p.mu[best][p.used[best]].copy(), diagnostics=diagnostics)


def _log_normal(nu: np.ndarray, cov: np.ndarray) -> np.ndarray:
    """``log N(nu; 0, cov)`` of (k, 2) innovations with (k, 2, 2) covariances."""
    d2 = association.mahalanobis_sq(nu, cov)
    return -0.5 * d2 - math.log(2 * math.pi) - 0.5 * np.log(np.linalg.det(cov))
