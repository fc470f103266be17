"""The EKF-SLAM state ``(x, y, theta, l1x, l1y, ...)`` on filterpy's ``ExtendedKalmanFilter``.

Standard EKF-SLAM (Thrun, Burgard & Fox, *Probabilistic Robotics*, Table 10.1 and section
10.2.3; Dissanayake et al., IEEE T-RA 17(3), 2001). filterpy fixes ``dim_x`` when the filter is
built (and caches an identity of that size), so the state grows in one of two ways
(``storage``):

* ``rebuild``: a new filter of the new size on every augmentation or removal, ``x`` and ``P``
  carried over — the filter is always exactly as large as the map;
* ``preallocate``: one filter with room for ``capacity`` landmarks, unused slots zero in ``x``
  and ``P`` (and in every Jacobian, so they never change) — every update costs as much as a
  full map.

Only the filter's public ``x``, ``P`` and ``update`` are used (``update: sparse`` writes ``x``
and ``P`` itself). The prediction is
done here on ``x`` and ``P`` directly, touching only the robot rows and columns (O(n));
filterpy's ``predict`` would multiply the full ``F`` (O(n³)) for the same result.
"""

from __future__ import annotations

from typing import Literal

import numpy as np

from toolkit import se2
from toolkit.landmarks import model
from toolkit.optional import require

Storage = Literal["rebuild", "preallocate"]


def _filter(dim_x: int):
    """A filterpy ``ExtendedKalmanFilter`` of state size ``dim_x`` (filterpy is optional)."""
    require("filterpy")
    from filterpy.kalman import ExtendedKalmanFilter

    return ExtendedKalmanFilter(dim_x=dim_x, dim_z=2)


def wrapped_residual(z: np.ndarray, hx: np.ndarray) -> np.ndarray:
    """``z - h(x)`` of stacked (range, bearing) rows, bearings wrapped to ``[-pi, pi)``."""
    y = z - hx
    y[1::2] = se2.wrap_angle(y[1::2])
    return y


class LandmarkEkf:
    """Robot pose and landmark positions with their joint covariance.

    Parameters
    ----------
    pose : ndarray, shape (3,)
        Initial pose (the map frame is anchored there: its covariance is zero).
    storage : {"rebuild", "preallocate"}
    capacity : int
        Landmark slots of ``preallocate``.
    """

    def __init__(self, pose: np.ndarray, storage: Storage = "rebuild", capacity: int = 1000):
        self.storage, self.capacity = storage, capacity
        self.n = 0  #: landmarks in the state
        self._kf = _filter(3 + 2 * capacity if storage == "preallocate" else 3)
        self._kf.x[:] = 0.0
        self._kf.P[:] = 0.0
        self._kf.x[:3, 0] = pose

    @property
    def dim(self) -> int:
        """Used state dimension ``3 + 2 n``."""
        return 3 + 2 * self.n

    @property
    def x(self) -> np.ndarray:
        """State mean, shape (dim,) (a view)."""
        return self._kf.x[: self.dim, 0]

    @property
    def P(self) -> np.ndarray:  # noqa: N802  (the filter's own name)
        """State covariance, shape (dim, dim) (a view)."""
        return self._kf.P[: self.dim, : self.dim]

    @property
    def pose(self) -> np.ndarray:
        return self._kf.x[:3, 0].copy()

    def landmarks(self) -> np.ndarray:
        """Landmark means, shape (n, 2)."""
        return self.x[3:].reshape(-1, 2).copy()

    def predict(self, u: np.ndarray, cov_u: np.ndarray) -> None:
        """Odometry prediction ``x_r ← x_r ⊕ u``, ``P_rr ← F P_rr Fᵀ + V Σ_u Vᵀ``,
        ``P_rm ← F P_rm``.

        Parameters
        ----------
        u : ndarray, shape (3,)
            Odometry increment in the robot frame.
        cov_u : ndarray, shape (3, 3)
            Its covariance.
        """
        x, P = self._kf.x, self._kf.P
        f, v = model.motion_jacobians(x[:3, 0], u)
        x[:3, 0] = se2.compose(x[:3, 0], u)
        d = self.dim
        P[:3, :3] = f @ P[:3, :3] @ f.T + v @ cov_u @ v.T
        P[:3, 3:d] = f @ P[:3, 3:d]
        P[3:d, :3] = P[:3, 3:d].T

    def innovation_covariances(self) -> tuple[np.ndarray, np.ndarray]:
        """Predicted observation of every landmark and ``H P Hᵀ`` (without R).

        Returns
        -------
        z_hat : ndarray, shape (n, 2)
        hph : ndarray, shape (n, 2, 2)
        """
        pose, lms = self.pose, self.landmarks()
        if self.n == 0:
            return np.zeros((0, 2)), np.zeros((0, 2, 2))
        h_pose, h_lm = model.observation_jacobians(pose, lms)
        P = self.P
        idx = 3 + 2 * np.arange(self.n)
        p_rr = P[:3, :3]
        p_rl = np.stack([P[:3, idx], P[:3, idx + 1]], axis=-1).transpose(1, 0, 2)  # (n, 3, 2)
        p_ll = np.stack([np.stack([P[idx, idx], P[idx, idx + 1]], -1),
                         np.stack([P[idx + 1, idx], P[idx + 1, idx + 1]], -1)], -2)
        cross = h_pose @ p_rl @ np.swapaxes(h_lm, 1, 2)
        hph = h_pose @ p_rr @ np.swapaxes(h_pose, 1, 2) + cross + np.swapaxes(cross, 1, 2) \
            + h_lm @ p_ll @ np.swapaxes(h_lm, 1, 2)
        return model.observe(pose, lms), hph

    def touched_jacobian(self, landmark_indices: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """The state columns that observing these landmarks touches, and H on them.

        Returns
        -------
        cols : ndarray of int, shape (3 + 2k,)
            The robot's three, then each landmark's two (repeated if a landmark is).
        h : ndarray, shape (2k, 3 + 2k)
            Observation ``i`` has its pose block in columns 0-2 and its landmark block in
            columns ``3 + 2i``, ``4 + 2i``.
        """
        idx = np.asarray(landmark_indices, dtype=np.int64)
        h_pose, h_lm = model.observation_jacobians(self.pose, self.landmarks()[idx])
        k = len(idx)
        h = np.zeros((2 * k, 3 + 2 * k))
        for i in range(k):
            h[2 * i: 2 * i + 2, :3] = h_pose[i]
            h[2 * i: 2 * i + 2, 3 + 2 * i: 5 + 2 * i] = h_lm[i]
        cols = np.concatenate([np.arange(3), (3 + 2 * idx[:, None] + np.arange(2)).ravel()])
        return cols, h

    def jacobian(self, landmark_indices: np.ndarray) -> np.ndarray:
        """Stacked measurement Jacobian of the given landmarks, shape (2k, filter dim)."""
        cols, h = self.touched_jacobian(landmark_indices)
        H = np.zeros((len(h), self._kf.dim_x))
        np.add.at(H, (slice(None), cols), h)  # a repeated landmark's blocks add up
        return H

    def joint_d2(self, landmark_indices: np.ndarray, z: np.ndarray, r: np.ndarray) -> float:
        """Squared Mahalanobis distance of the stacked innovation of a joint hypothesis."""
        cols, h = self.touched_jacobian(landmark_indices)
        s = h @ self.P[np.ix_(cols, cols)] @ h.T + _block_diag(r)
        nu = wrapped_residual(z.reshape(-1), model.observe(self.pose, self.landmarks()[
            landmark_indices]).reshape(-1))
        return float(nu @ np.linalg.solve(s, nu))

    def update(self, landmark_indices: np.ndarray, z: np.ndarray, r: np.ndarray,
               method: str = "filterpy") -> float:
        """One update with the stacked observations of paired landmarks.

        ``method`` ``filterpy``: ``ExtendedKalmanFilter.update`` with the full Jacobian; its
        Joseph-form covariance update ``(I − KH) P (I − KH)ᵀ + K R Kᵀ`` costs O(n³).
        ``sparse``: the same gain, with the covariance update ``P − K S Kᵀ`` (Probabilistic
        Robotics, Table 10.1 line 20) computed from the robot and paired-landmark columns only,
        O(n² k).

        Parameters
        ----------
        landmark_indices : ndarray of int, shape (k,)
        z : ndarray, shape (k, 2)
            Observed (range, bearing).
        r : ndarray, shape (k, 2, 2)
            Their covariances.

        Returns
        -------
        float
            The normalised innovation squared ``νᵀ S⁻¹ ν`` (χ² with 2k dof if consistent).
        """
        if len(landmark_indices) == 0:
            return 0.0
        idx = np.asarray(landmark_indices)
        if method == "sparse":
            return self._sparse_update(idx, z, r)

        def hx(x):
            lms = x[3:, 0].reshape(-1, 2)[idx]
            return model.observe(x[:3, 0], lms).reshape(-1, 1)

        self._kf.update(z.reshape(-1, 1), lambda _x: self.jacobian(idx), hx, R=_block_diag(r),
                        residual=wrapped_residual)
        self._kf.x[2, 0] = se2.wrap_angle(self._kf.x[2, 0])
        self._kf.P = 0.5 * (self._kf.P + self._kf.P.T)  # rounding must not break the symmetry
        y = self._kf.y[:, 0]
        return float(y @ self._kf.SI @ y)

    def _sparse_update(self, idx: np.ndarray, z: np.ndarray, r: np.ndarray) -> float:
        """The Kalman update through the columns that H touches (see :meth:`update`)."""
        cols, h = self.touched_jacobian(idx)
        x, P = self._kf.x, self._kf.P
        d = self.dim
        pht = P[:d, cols] @ h.T
        s = h @ pht[cols] + _block_diag(r)
        s_inv = np.linalg.inv(s)
        gain = pht @ s_inv
        nu = wrapped_residual(z.reshape(-1), model.observe(self.pose, self.landmarks()[idx])
                              .reshape(-1))
        x[:d, 0] += gain @ nu
        x[2, 0] = se2.wrap_angle(x[2, 0])
        P[:d, :d] -= gain @ pht.T
        P[:d, :d] = 0.5 * (P[:d, :d] + P[:d, :d].T)
        return float(nu @ s_inv @ nu)

    def augment(self, z: np.ndarray, r: np.ndarray) -> None:
        """Add landmarks initialised from observations by the standard state augmentation
        (Durrant-Whyte & Bailey, "SLAM: part I", IEEE RAM 13(2), 2006; Dissanayake et al. 2001):
        ``m = g(x_r, z)``, ``P_mm = G_r P_rr G_rᵀ + G_z R G_zᵀ``, ``P_m· = G_r P_r·``.

        Parameters
        ----------
        z : ndarray, shape (k, 2)
            Range (m) and bearing (rad) of the new landmarks.
        r : ndarray, shape (k, 2, 2)
            Their covariances.
        """
        k = len(z)
        if k == 0:
            return
        pose = self.pose
        m = model.inverse_observation(pose, z)
        g_pose, g_z = model.inverse_jacobians(pose, z)
        d = self.dim
        new_d = d + 2 * k
        x, P = np.zeros(new_d), np.zeros((new_d, new_d))
        x[:d], P[:d, :d] = self.x, self.P
        x[d:] = m.reshape(-1)
        g_stack = g_pose.reshape(-1, 3)  # (2k, 3)
        P[d:, :d] = g_stack @ self.P[:3, :]
        P[:d, d:] = P[d:, :d].T
        measured = _block_diag(g_z @ r @ np.swapaxes(g_z, 1, 2))
        P[d:, d:] = g_stack @ self.P[:3, :3] @ g_stack.T + measured
        self._set(x, P, self.n + k)

    def remove(self, landmark_indices: np.ndarray) -> None:
        """Drop landmarks (marginalise them out: delete their rows and columns)."""
        drop = np.zeros(self.n, dtype=bool)
        drop[np.asarray(landmark_indices, dtype=int)] = True
        keep = np.concatenate([np.arange(3), 3 + np.flatnonzero(~drop).repeat(2) * 2
                               + np.tile([0, 1], int((~drop).sum()))])
        self._set(self.x[keep].copy(), self.P[np.ix_(keep, keep)].copy(), int((~drop).sum()))

    def _set(self, x: np.ndarray, P: np.ndarray, n: int) -> None:  # noqa: N803
        if self.storage == "rebuild":
            self._kf = _filter(len(x))
            self._kf.x, self._kf.P = x.reshape(-1, 1).copy(), P.copy()
        else:
            if n > self.capacity:
                raise ValueError(f"ekf: {n} landmarks exceed capacity {self.capacity} "
                                 "(raise the 'capacity' field or use storage 'rebuild')")
            self._kf.x[:] = 0.0
            self._kf.P[:] = 0.0
            self._kf.x[: len(x), 0] = x
            self._kf.P[: len(x), : len(x)] = P
        self.n = n


def _block_diag(blocks: np.ndarray) -> np.ndarray:
    """Block-diagonal matrix of (k, 2, 2) blocks, shape (2k, 2k)."""
    k = len(blocks)
    out = np.zeros((2 * k, 2 * k))
    for i, b in enumerate(blocks):
        out[2 * i: 2 * i + 2, 2 * i: 2 * i + 2] = b
    return out
