"""FastSLAM particles: a pose and one 2x2 EKF per landmark, stored as padded arrays.

Montemerlo, Thrun, Koller & Wegbreit, "FastSLAM: a factored solution to the simultaneous
localization and mapping problem", AAAI 2002, section 3: each of the ``N`` particles holds a
pose and ``L_i`` independent landmark Gaussians. Here all particles share arrays of ``C``
landmark slots (``used`` marks the filled ones), so every per-observation step is one numpy
expression over ``(N, C)``; ``C`` doubles when a particle runs out of slots.
"""

from __future__ import annotations

import numpy as np

from toolkit.landmarks import model


class LandmarkParticles:
    """Poses, landmark means and covariances, sighting quality and known ids of N particles.

    Parameters
    ----------
    n : int
        Number of particles.
    pose : ndarray, shape (3,)
        Start pose of every particle.
    capacity : int
        Initial landmark slots per particle.
    """

    def __init__(self, n: int, pose: np.ndarray, capacity: int = 64):
        self.poses = np.tile(np.asarray(pose, dtype=float), (n, 1))
        self.mu = np.zeros((n, capacity, 2))
        self.sigma = np.zeros((n, capacity, 2, 2))
        self.sigma[:] = np.eye(2)
        self.used = np.zeros((n, capacity), dtype=bool)
        self.quality = np.zeros((n, capacity))
        self.ids = np.full((n, capacity), -1, dtype=np.int64)
        self.log_w = np.zeros(n)

    def __len__(self) -> int:
        return len(self.poses)

    def counts(self) -> np.ndarray:
        """Landmarks per particle, shape (N,)."""
        return self.used.sum(axis=1)

    def ekf_update(self, rows: np.ndarray, cols: np.ndarray, nu: np.ndarray, h_lm: np.ndarray,
                   s: np.ndarray) -> None:
        """Update landmark ``cols[k]`` of particle ``rows[k]`` with innovation ``nu[k]``.

        ``K = Σ Hᵀ S⁻¹``, ``μ ← μ + K ν``, ``Σ ← (I − K H) Σ`` (Montemerlo et al. 2002, Eq. 5).

        Parameters
        ----------
        rows, cols : ndarray of int, shape (k,)
        nu : ndarray, shape (k, 2)
        h_lm : ndarray, shape (k, 2, 2)
        s : ndarray, shape (k, 2, 2)
            Innovation covariances used for the gain.
        """
        sig = self.sigma[rows, cols]
        gain = sig @ np.swapaxes(h_lm, -1, -2) @ np.linalg.inv(s)
        self.mu[rows, cols] += np.einsum("kij,kj->ki", gain, nu)
        new_sig = (np.eye(2) - gain @ h_lm) @ sig
        self.sigma[rows, cols] = 0.5 * (new_sig + np.swapaxes(new_sig, -1, -2))
        self.quality[rows, cols] += 1.0

    def add(self, rows: np.ndarray, z: np.ndarray, r: np.ndarray, landmark_id: int,
            quality: float) -> None:
        """Start a landmark from observation ``z`` (2,) with covariance ``r`` in each of ``rows``.

        ``μ = g(x, z)``, ``Σ = G_z R G_zᵀ`` (the inverse observation model; Montemerlo 2002).
        """
        if len(rows) == 0:
            return
        slot = np.argmin(self.used[rows], axis=1)
        full = self.used[rows, slot]
        if full.any():
            self._grow()
            slot = np.argmin(self.used[rows], axis=1)
        zs = np.broadcast_to(z, (len(rows), 1, 2))
        self.mu[rows, slot] = model.inverse_observation(self.poses[rows], zs)[:, 0]
        g_z = model.inverse_jacobians(self.poses[rows], zs)[1][:, 0]
        self.sigma[rows, slot] = g_z @ r @ np.swapaxes(g_z, -1, -2)
        self.used[rows, slot] = True
        self.quality[rows, slot] = quality
        self.ids[rows, slot] = landmark_id

    def remove_below(self, threshold: float) -> int:
        """Drop the landmarks whose quality fell below ``threshold``; return how many."""
        drop = self.used & (self.quality < threshold)
        self.used &= ~drop
        return int(drop.sum())

    def resample(self, ancestors: np.ndarray) -> None:
        """Replace the particles by copies of ``ancestors`` (N,) and reset the weights."""
        for name in ("poses", "mu", "sigma", "used", "quality", "ids"):
            setattr(self, name, getattr(self, name)[ancestors])
        self.log_w = np.zeros(len(ancestors))

    def _grow(self) -> None:
        n, c = self.used.shape
        pad = ((0, 0), (0, c))
        self.mu = np.pad(self.mu, pad + ((0, 0),))
        eye = np.broadcast_to(np.eye(2), (n, c, 2, 2))
        self.sigma = np.concatenate([self.sigma, eye], axis=1)
        self.used = np.pad(self.used, pad)
        self.quality = np.pad(self.quality, pad)
        self.ids = np.pad(self.ids, pad, constant_values=-1)
