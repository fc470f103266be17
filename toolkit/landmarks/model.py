"""Range-bearing observations of point landmarks and the odometry motion model, with Jacobians.

The standard formulation of EKF-SLAM and FastSLAM: Thrun, Burgard & Fox, *Probabilistic
Robotics* (2005), section 7.4 (Eq. 7.12–7.14, the range-bearing model and its Jacobian),
section 10.2 (EKF-SLAM with known correspondences) and Table 5.6 (the odometry motion
model's rotation–translation–rotation noise); Montemerlo et al., "FastSLAM: a factored
solution to the simultaneous localization and mapping problem", AAAI 2002.

Poses are ``(x, y, theta)`` (m, rad); observations ``(range, bearing)`` (m, rad, robot frame).
Every function is vectorised over landmarks or observations, and the observation functions
also over leading batch axes (one pose per particle: ``pose (..., 3)``, ``landmarks (..., L, 2)``).
"""

from __future__ import annotations

import numpy as np

from toolkit import se2


def observe(pose: np.ndarray, landmarks: np.ndarray) -> np.ndarray:
    """Predicted observations ``h(x, m) = (|m - p|, atan2(m_y - y, m_x - x) - theta)`` (Eq. 7.12).

    Parameters
    ----------
    pose : ndarray, shape (..., 3)
    landmarks : ndarray, shape (..., L, 2), metres

    Returns
    -------
    ndarray, shape (..., L, 2)
        Range (m) and bearing (rad, wrapped).
    """
    d = np.asarray(landmarks, dtype=float) - pose[..., None, :2]
    rng = np.hypot(d[..., 0], d[..., 1])
    bearing = se2.wrap_angle(np.arctan2(d[..., 1], d[..., 0]) - pose[..., None, 2])
    return np.stack([rng, bearing], axis=-1)


def observation_jacobians(pose: np.ndarray, landmarks: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Jacobians of :func:`observe` with respect to the pose and to the landmark (Eq. 7.14).

    Parameters
    ----------
    pose : ndarray, shape (..., 3)
    landmarks : ndarray, shape (..., L, 2)

    Returns
    -------
    h_pose : ndarray, shape (..., L, 2, 3)
        ``d(r, b) / d(x, y, theta)``.
    h_landmark : ndarray, shape (..., L, 2, 2)
        ``d(r, b) / d(m_x, m_y)``; equals ``-h_pose[..., :2]``.
    """
    d = np.asarray(landmarks, dtype=float) - pose[..., None, :2]
    dx, dy = d[..., 0], d[..., 1]
    q = np.maximum(dx * dx + dy * dy, 1e-12)
    r = np.sqrt(q)
    h_landmark = np.empty(d.shape[:-1] + (2, 2))
    h_landmark[..., 0, 0], h_landmark[..., 0, 1] = dx / r, dy / r
    h_landmark[..., 1, 0], h_landmark[..., 1, 1] = -dy / q, dx / q
    h_pose = np.zeros(d.shape[:-1] + (2, 3))
    h_pose[..., :2] = -h_landmark
    h_pose[..., 1, 2] = -1.0
    return h_pose, h_landmark


def inverse_observation(pose: np.ndarray, z: np.ndarray) -> np.ndarray:
    """Landmark positions ``m = p + r (cos(theta + b), sin(theta + b))`` of observations.

    Parameters
    ----------
    pose : ndarray, shape (..., 3)
    z : ndarray, shape (..., M, 2)
        Range (m) and bearing (rad).

    Returns
    -------
    ndarray, shape (..., M, 2), metres, world frame
    """
    z = np.asarray(z, dtype=float)
    a = pose[..., None, 2] + z[..., 1]
    return pose[..., None, :2] + z[..., :1] * np.stack([np.cos(a), np.sin(a)], axis=-1)


def inverse_jacobians(pose: np.ndarray, z: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Jacobians of :func:`inverse_observation` with respect to the pose and the observation.

    Parameters
    ----------
    pose : ndarray, shape (..., 3)
    z : ndarray, shape (..., M, 2)

    Returns
    -------
    g_pose : ndarray, shape (..., M, 2, 3)
    g_z : ndarray, shape (..., M, 2, 2)
        With respect to (range, bearing).
    """
    z = np.asarray(z, dtype=float)
    a = pose[..., None, 2] + z[..., 1]
    c, s, r = np.cos(a), np.sin(a), z[..., 0]
    g_pose = np.zeros(z.shape[:-1] + (2, 3))
    g_pose[..., 0, 0] = g_pose[..., 1, 1] = 1.0
    g_pose[..., 0, 2], g_pose[..., 1, 2] = -r * s, r * c
    g_z = np.empty(z.shape[:-1] + (2, 2))
    g_z[..., 0, 0], g_z[..., 0, 1] = c, -r * s
    g_z[..., 1, 0], g_z[..., 1, 1] = s, r * c
    return g_pose, g_z


def motion_jacobians(pose: np.ndarray, u: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Jacobians of ``x' = pose ⊕ u`` with respect to the pose (F) and the increment (V).

    Parameters
    ----------
    pose : ndarray, shape (3,)
    u : ndarray, shape (3,)
        Odometry increment ``(dx, dy, dtheta)`` in the frame of ``pose``.

    Returns
    -------
    f : ndarray, shape (3, 3)
    v : ndarray, shape (3, 3)
    """
    c, s = np.cos(pose[2]), np.sin(pose[2])
    f = np.eye(3)
    f[0, 2] = -s * u[0] - c * u[1]
    f[1, 2] = c * u[0] - s * u[1]
    v = np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])
    return f, v


def odometry_covariance(u: np.ndarray, alphas: tuple[float, float, float, float],
                        floor: tuple[float, float, float] = (1e-6, 1e-6, 1e-7)) -> np.ndarray:
    """Covariance of an odometry increment under the rotation–translation–rotation model.

    The increment is decomposed into ``rot1 = atan2(dy, dx)``, ``trans = |(dx, dy)|`` and
    ``rot2 = dtheta - rot1`` with independent variances ``alpha1 rot1² + alpha2 trans²``,
    ``alpha3 trans² + alpha4 (rot1² + rot2²)`` and ``alpha1 rot2² + alpha2 trans²`` (Probabilistic
    Robotics, Table 5.6), propagated to ``(dx, dy, dtheta)`` through the Jacobian of the
    decomposition's inverse.

    Parameters
    ----------
    u : ndarray, shape (3,)
        ``(dx, dy, dtheta)``, m and rad.
    alphas : tuple of 4 floats
        ``alpha1`` (rad²/rad²), ``alpha2`` (rad²/m²), ``alpha3`` (m²/m²), ``alpha4`` (m²/rad²).
    floor : tuple of 3 floats
        Variances added to ``(dx, dy, dtheta)`` so that a standstill is not noise-free
        (m², m², rad²).

    Returns
    -------
    ndarray, shape (3, 3)
    """
    a1, a2, a3, a4 = alphas
    trans = float(np.hypot(u[0], u[1]))
    rot1 = float(np.arctan2(u[1], u[0])) if trans > 1e-6 else 0.0
    if abs(rot1) > np.pi / 2:  # driving backwards: keep rot1 small, flip the translation
        rot1, trans = float(se2.wrap_angle(rot1 + np.pi)), -trans
    rot2 = float(se2.wrap_angle(u[2] - rot1))
    m = np.diag([a1 * rot1**2 + a2 * trans**2,
                 a3 * trans**2 + a4 * (rot1**2 + rot2**2),
                 a1 * rot2**2 + a2 * trans**2])
    c, s = np.cos(rot1), np.sin(rot1)
    j = np.array([[-trans * s, c, 0.0], [trans * c, s, 0.0], [1.0, 0.0, 1.0]])
    return j @ m @ j.T + np.diag(floor)
