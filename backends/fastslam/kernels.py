"""Numba kernel of FastSLAM's per-observation hot loop: every particle's most likely landmark.

For one observation ``z`` it visits the used landmark slots of every particle once, forms
the range-bearing prediction, its Jacobians (Probabilistic Robotics, Eq. 7.14) and the
innovation covariance ``S = H Σ Hᵀ + R`` in closed 2x2 form, and keeps the slot of largest
likelihood ``N(ν; 0, S)`` (Montemerlo et al., AAAI 2002, section 4). Numpy over the padded
``(N, C)`` slots spent most of its time in batched ``solve`` and ``det`` of 2x2 matrices.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

_LOG_2PI = math.log(2.0 * math.pi)


@njit(cache=True)
def _wrap(a):
    return (a + math.pi) % (2.0 * math.pi) - math.pi


@njit(cache=True)
def best_landmarks(poses, mu, sigma, used, ids, z, r, landmark_id, known):
    """Most likely landmark slot of every particle for observation ``z``.

    Parameters
    ----------
    poses : ndarray, shape (N, 3)
    mu : ndarray, shape (N, C, 2)
    sigma : ndarray, shape (N, C, 2, 2)
    used : ndarray of bool, shape (N, C)
    ids : ndarray of int, shape (N, C)
    z : ndarray, shape (2,)
        Range (m), bearing (rad).
    r : ndarray, shape (2, 2)
        Its covariance.
    landmark_id : int
        With ``known``, only slots of this id are candidates.
    known : bool

    Returns
    -------
    slot : ndarray of int, shape (N,)
        Best slot, -1 where the particle has no candidate.
    d2, log_lik : ndarray, shape (N,)
        Squared Mahalanobis distance and ``log N(ν; 0, S)`` of that slot (inf / -inf if none).
    nu : ndarray, shape (N, 2)
    h_pose : ndarray, shape (N, 2, 3)
    h_lm : ndarray, shape (N, 2, 2)
    s : ndarray, shape (N, 2, 2)
    """
    n, c = used.shape
    slot = np.full(n, -1, dtype=np.int64)
    d2_out = np.full(n, np.inf)
    ll_out = np.full(n, -np.inf)
    nu = np.zeros((n, 2))
    h_pose = np.zeros((n, 2, 3))
    h_lm = np.zeros((n, 2, 2))
    s_out = np.zeros((n, 2, 2))
    for i in range(n):
        x, y, th = poses[i, 0], poses[i, 1], poses[i, 2]
        for j in range(c):
            if not used[i, j] or (known and ids[i, j] != landmark_id):
                continue
            dx, dy = mu[i, j, 0] - x, mu[i, j, 1] - y
            q = max(dx * dx + dy * dy, 1e-12)
            rr = math.sqrt(q)
            n0 = z[0] - rr
            n1 = _wrap(z[1] - _wrap(math.atan2(dy, dx) - th))
            a, b, cc, d = dx / rr, dy / rr, -dy / q, dx / q  # H_m = [[a, b], [cc, d]]
            s00, s01, s11 = sigma[i, j, 0, 0], sigma[i, j, 0, 1], sigma[i, j, 1, 1]
            t00, t01 = a * s00 + b * s01, a * s01 + b * s11  # row 0 of H Σ
            t10, t11 = cc * s00 + d * s01, cc * s01 + d * s11
            S00 = t00 * a + t01 * b + r[0, 0]
            S01 = t00 * cc + t01 * d + r[0, 1]
            S11 = t10 * cc + t11 * d + r[1, 1]
            det = S00 * S11 - S01 * S01
            d2 = (S11 * n0 * n0 - 2.0 * S01 * n0 * n1 + S00 * n1 * n1) / det
            ll = -0.5 * d2 - _LOG_2PI - 0.5 * math.log(det)
            if ll > ll_out[i]:
                slot[i], d2_out[i], ll_out[i] = j, d2, ll
                nu[i, 0], nu[i, 1] = n0, n1
                h_lm[i, 0, 0], h_lm[i, 0, 1], h_lm[i, 1, 0], h_lm[i, 1, 1] = a, b, cc, d
                h_pose[i, 0, 0], h_pose[i, 0, 1] = -a, -b
                h_pose[i, 1, 0], h_pose[i, 1, 1], h_pose[i, 1, 2] = -cc, -d, -1.0
                h_pose[i, 0, 2] = 0.0
                s_out[i, 0, 0], s_out[i, 0, 1] = S00, S01
                s_out[i, 1, 0], s_out[i, 1, 1] = S01, S11
    return slot, d2_out, ll_out, nu, h_pose, h_lm, s_out
