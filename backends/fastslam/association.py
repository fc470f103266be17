"""Per-particle data association of one observation (Montemerlo et al., AAAI 2002, section 4).

Every particle decides for itself: the landmark of largest likelihood inside the χ² gate (or
the one with the observation's id), a new landmark when the observation is outside the
new-landmark gate of all of them — the likelihood threshold ``p0`` of the paper, taken at
the gate's edge — or neither (an ambiguous observation, weighted by its best candidate but
not used to update).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from backends.fastslam.kernels import best_landmarks
from backends.fastslam.particles import LandmarkParticles


@dataclass
class Pairing:
    """One observation against every particle's map.

    Attributes
    ----------
    cols : ndarray of int, shape (N,)
        Landmark slot per particle, -1 for none.
    new : ndarray of bool, shape (N,)
        Particles that start a new landmark.
    log_likelihood : ndarray, shape (N,)
        ``log N(ν; 0, S)`` of the chosen (or best) landmark, ``log p0`` for a new one.
    nu, h_pose, h_lm, s_lm : ndarray, shapes (N, 2), (N, 2, 3), (N, 2, 2), (N, 2, 2)
        Innovation, Jacobians and innovation covariance ``H_m Σ H_mᵀ + R`` of the chosen (or
        best) slot.
    """

    cols: np.ndarray
    new: np.ndarray
    log_likelihood: np.ndarray
    nu: np.ndarray
    h_pose: np.ndarray
    h_lm: np.ndarray
    s_lm: np.ndarray


def pair_observation(particles: LandmarkParticles, z: np.ndarray, r: np.ndarray,
                     landmark_id: int, known: bool, gate: float, new_gate: float,
                     poses: np.ndarray | None = None) -> Pairing:
    """Associate observation ``z`` (2,) with covariance ``r`` (2, 2) in every particle.

    Parameters
    ----------
    particles : LandmarkParticles
    z, r : ndarray
        Range (m), bearing (rad) and their covariance.
    landmark_id : int
        The observation's id (used when ``known``).
    known : bool
        Associate by id instead of by likelihood.
    gate, new_gate : float
        χ² thresholds of association and of a new landmark.
    poses : ndarray, shape (N, 3), optional
        Poses to predict from (FastSLAM 2.0 uses the proposal mean); default the particles'.
    """
    poses = particles.poses if poses is None else poses
    slot, d2, log_lik, nu, h_pose, h_lm, s = best_landmarks(
        poses, particles.mu, particles.sigma, particles.used, particles.ids,
        np.asarray(z, dtype=float), np.asarray(r, dtype=float), int(landmark_id), bool(known))
    if known:
        cols, new = slot, slot < 0
    else:
        cols, new = np.where(d2 < gate, slot, -1), d2 > new_gate
    log_p0 = -0.5 * new_gate - math.log(2 * math.pi) - 0.5 * math.log(np.linalg.det(r))
    empty = slot < 0
    s[empty] = r  # innovation covariance of a new landmark: the measurement's alone
    return Pairing(cols=cols, new=new, log_likelihood=np.where(new | empty, log_p0, log_lik),
                   nu=nu, h_pose=h_pose, h_lm=h_lm, s_lm=s)
