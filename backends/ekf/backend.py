"""The ``ekf`` backend: EKF-SLAM with point landmarks on filterpy.

Per step (Thrun, Burgard & Fox, *Probabilistic Robotics*, Table 10.1 with unknown
correspondences, section 10.3): predict with the odometry increment and its covariance;
predict every landmark's observation and innovation covariance; pair the step's observations
with landmarks (known ids, χ²-gated nearest neighbour, or JCBB); one stacked filterpy
``update`` with the pairs; count sightings and misses and remove unreliable young landmarks;
confirm tentative landmarks from the unpaired observations and add them to the state.
"""

from __future__ import annotations

import numpy as np

from backends.ekf.config import EkfConfig
from backends.ekf.state import LandmarkEkf
from backends.ekf.tentative import TentativeLandmarks
from toolkit import se2
from toolkit.backend import Estimate, OnlineBackend
from toolkit.landmarks import association, model
from toolkit.landmarks.inputs import landmark_inputs
from toolkit.registry import register_backend
from toolkit.types import Log, Trajectory


@register_backend("ekf", config=EkfConfig, needs={"odometry"})
class EkfBackend(OnlineBackend):
    """EKF-SLAM (filterpy) on point landmarks from the log or extracted from its scans."""

    config: EkfConfig

    def start(self, log: Log, rng: np.random.Generator) -> np.ndarray:
        cfg = self.config
        inputs = landmark_inputs(log, cfg, "ekf")
        self._obs, self._cov_u = inputs.observations, inputs.odometry_covariance
        self._fov = inputs.field_of_view
        self._ekf = LandmarkEkf(log.initial_pose, cfg.storage, cfg.capacity)
        self._ids = np.zeros(0, dtype=np.int64)
        self._quality, self._seen = np.zeros(0), np.zeros(0, dtype=np.int64)
        self._gate = association.gate(cfg.gate_probability)
        self._new_gate = association.gate(cfg.new_landmark_probability)
        self._tentative = TentativeLandmarks(cfg.confirm_after, cfg.tentative_timeout, self._gate)
        self._stats = dict(observations=len(self._obs), paired=0, ambiguous=0, confirmed=0,
                           removed=0, updates=0, nis_sum=0.0, dof_sum=0)
        self._counts: list[int] = []
        self._observe(0)
        return self._ekf.pose

    def step(self, k: int, log: Log) -> np.ndarray:
        self._ekf.predict(log.odometry[k - 1], self._cov_u[k - 1])
        self._observe(k)
        return self._ekf.pose

    def _observe(self, k: int) -> None:
        idx = self._obs.at_step(k)
        if len(idx):
            z = np.stack([self._obs.ranges[idx], self._obs.bearings[idx]], axis=-1)
            r = self.config.measurement_noise_scale * self._obs.covariance[idx]
            ids = self._obs.ids[idx]
            if self.config.association == "known":
                pairs, new = self._pair_known(ids)
                self._update(pairs, z, r)
            else:
                pairs, new, z_hat = self._pair_unknown(z, r)
                self._update(pairs, z, r)
                if self.config.remove_unreliable:
                    self._remove_unreliable(pairs, z_hat)
            self._add(k, z[new], r[new], ids[new])
        self._counts.append(self._ekf.n)

    def _pair_known(self, ids: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        index = {int(i): j for j, i in enumerate(self._ids)}
        pairs = np.array([index.get(int(i), -1) for i in ids], dtype=np.int64)
        first = np.zeros(len(ids), dtype=bool)
        first[np.unique(ids, return_index=True)[1]] = True
        return pairs, (pairs < 0) & first

    def _pair_unknown(self, z: np.ndarray, r: np.ndarray) -> tuple[np.ndarray, ...]:
        """Pairs (landmark index or -1), which unpaired observations are new landmarks, and
        every landmark's predicted observation (N, 2)."""
        z_hat, hph = self._ekf.innovation_covariances()
        nu = z[:, None, :] - z_hat[None, :, :]
        nu[..., 1] = se2.wrap_angle(nu[..., 1])
        d2 = association.mahalanobis_sq(nu, hph[None] + r[:, None])
        if self.config.association == "jcbb":
            pairs = association.joint_compatibility(
                d2 < self._gate, lambda h: self._ekf.joint_d2(
                    np.array([j for _, j in h]), z[[i for i, _ in h]], r[[i for i, _ in h]]),
                self.config.gate_probability)
        else:
            pairs = association.nearest_neighbour(d2, self._gate)
        far = d2.min(axis=1) > self._new_gate if d2.shape[1] else np.ones(len(z), dtype=bool)
        new = (pairs < 0) & far
        self._stats["ambiguous"] += int(((pairs < 0) & ~far).sum())
        return pairs, new, z_hat

    def _update(self, pairs: np.ndarray, z: np.ndarray, r: np.ndarray) -> None:
        """Update with the paired observations."""
        paired = pairs >= 0
        if paired.any():
            self._stats["nis_sum"] += self._ekf.update(pairs[paired], z[paired], r[paired],
                                                    self.config.update)
            self._stats["dof_sum"] += 2 * int(paired.sum())
            self._stats["updates"] += 1
            self._stats["paired"] += int(paired.sum())

    def _remove_unreliable(self, pairs: np.ndarray, z_hat: np.ndarray) -> None:
        """Count sightings and misses (landmarks predicted in view, ``z_hat`` from before the
        update, but not paired) and remove the young landmarks whose quality fell below 0."""
        seen = np.zeros(self._ekf.n, dtype=bool)
        seen[pairs[pairs >= 0]] = True
        self._seen += seen
        self._quality += seen - self.config.miss_penalty * (self._fov.contains(z_hat) & ~seen)
        drop = np.flatnonzero((self._quality < 0) & (self._seen < self.config.keep_after))
        if len(drop):
            self._ekf.remove(drop)
            keep = np.ones(len(self._ids), dtype=bool)
            keep[drop] = False
            self._ids, self._quality, self._seen = (
                self._ids[keep], self._quality[keep], self._seen[keep])
            self._stats["removed"] += len(drop)

    def _add(self, k: int, z: np.ndarray, r: np.ndarray, ids: np.ndarray) -> None:
        """Add new landmarks: at once with known ids, else once the tentative list confirms."""
        if self.config.association != "known" and len(z):
            p_rr = self._ekf.P[:3, :3]
            g_pose, g_z = model.inverse_jacobians(self._ekf.pose, z)
            cov = g_pose @ p_rr @ np.swapaxes(g_pose, 1, 2) + g_z @ r @ np.swapaxes(g_z, 1, 2)
            confirmed = self._tentative.observe(k, model.inverse_observation(self._ekf.pose, z),
                                                cov)
            z, r, ids = z[confirmed], r[confirmed], ids[confirmed]
            self._stats["confirmed"] += int(confirmed.sum())
        if not len(z):
            return
        self._ekf.augment(z, r)
        start = float(self.config.confirm_after if self.config.association != "known" else 1)
        self._ids = np.concatenate([self._ids, ids])
        self._quality = np.concatenate([self._quality, np.full(len(z), start)])
        self._seen = np.concatenate([self._seen, np.full(len(z), int(start), dtype=np.int64)])

    def finish(self, log: Log, trajectory: Trajectory) -> Estimate:
        s = self._stats
        diagnostics = {
            "landmarks": self._ekf.n, "landmarks_per_step": self._counts,
            "observations": s["observations"], "paired": s["paired"],
            "ambiguous": s["ambiguous"], "confirmed": s["confirmed"], "removed": s["removed"],
            "tentative_left": len(self._tentative), "updates": s["updates"],
            "mean_nis_per_dof": s["nis_sum"] / s["dof_sum"] if s["dof_sum"] else None,
            "landmark_ids": self._ids.tolist(),
        }
        return Estimate(trajectory=trajectory, landmarks=self._ekf.landmarks(),
                        diagnostics=diagnostics)
