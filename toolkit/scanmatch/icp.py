"""ICP refinement of a scan match: point-to-line Gauss-Newton, point-to-point, or open3d.

Point-to-line: every query point is paired with its nearest reference point within
``icp_max_distance``, and the distance to the line through that point along its normal is
minimised. This is the metric of Censi, "An ICP variant using a point-to-line metric",
ICRA 2008 (PLICP), solved here by Gauss-Newton on the linearised rotation as in Low,
"Linear least-squares optimization for point-to-plane ICP surface registration", 2004, with
normals from a PCA of each reference point's neighbours and Cauchy weights (scale
``sigma``) against outliers that pass the gate.

Point-to-point: the same pairs, and the rigid motion that minimises the weighted squared
distances between them in closed form (Besl & McKay, "A method for registration of 3-D
shapes", PAMI 1992; the 2D solution of Arun, Huang & Blostein, PAMI 1987), with the same
Cauchy weights.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy.spatial import cKDTree

from toolkit import se2
from toolkit.optional import require
from toolkit.scanmatch.config import ScanMatchConfig
from toolkit.scanmatch.result import MatchResult, failed, usable_hits, window_covariance

#: Neighbours (the point included) whose PCA gives a reference point's normal.
NORMAL_NEIGHBOURS = 5
#: Neighbours farther than this do not count for the normal, m.
NORMAL_RADIUS = 0.5
#: ICP stops once a step moves less than this, m and rad.
CONVERGED_STEP = 1e-5


@dataclass(frozen=True, eq=False)
class LineCloud:
    """Reference points with normals and a KD-tree: what point-to-line ICP matches against.

    Attributes
    ----------
    points : ndarray, shape (N, 2)
        Reference points that have a normal, metres.
    normals : ndarray, shape (N, 2)
        Unit normals of the local line through each point.
    tree : scipy.spatial.cKDTree
        Over ``points``.
    """

    points: np.ndarray
    normals: np.ndarray
    tree: cKDTree

    def __len__(self) -> int:
        return len(self.points)

    @classmethod
    def from_points(cls, points: np.ndarray) -> "LineCloud":
        """Normals by PCA of the ``NORMAL_NEIGHBOURS`` nearest points within ``NORMAL_RADIUS``;
        points with fewer than 3 such neighbours are dropped. ``points`` (N, 2), metres."""
        pts = usable_hits(points)
        if len(pts) < 3:
            return cls(pts[:0], pts[:0], cKDTree(pts[:0].reshape(0, 2)))
        dist, idx = cKDTree(pts).query(pts, k=min(NORMAL_NEIGHBOURS, len(pts)),
                                       distance_upper_bound=NORMAL_RADIUS)
        near = np.isfinite(dist)
        keep = near.sum(axis=1) >= 3
        nbrs = pts[np.where(near, idx, 0)]
        weight = near[..., None].astype(float)
        mean = (nbrs * weight).sum(axis=1) / weight.sum(axis=1)
        d = (nbrs - mean[:, None, :]) * weight
        sxx, syy = (d[..., 0] ** 2).sum(axis=1), (d[..., 1] ** 2).sum(axis=1)
        sxy = (d[..., 0] * d[..., 1]).sum(axis=1)
        along = 0.5 * np.arctan2(2.0 * sxy, sxx - syy)  # principal axis of the 2x2 scatter
        normals = np.column_stack([-np.sin(along), np.cos(along)])
        points_kept = np.ascontiguousarray(pts[keep])
        return cls(points_kept, np.ascontiguousarray(normals[keep]), cKDTree(points_kept))


def icp_refine(reference: np.ndarray, query: np.ndarray, guess: np.ndarray,
               config: ScanMatchConfig = ScanMatchConfig()) -> MatchResult:
    """Refine a relative pose by ICP.

    Parameters
    ----------
    reference : ndarray, shape (N, 2)
        Reference points in the reference frame, metres.
    query : ndarray, shape (M, 2)
        Hit points in the query robot frame, metres; beyond ``config.max_range`` dropped.
    guess : ndarray, shape (3,)
        Initial relative pose (x, y, theta).
    config : ScanMatchConfig
        ``icp="open3d"`` uses open3d's point-to-plane ICP (on the same normals),
        ``"point_to_point"`` :func:`_point_to_point`; anything else point-to-line.

    Returns
    -------
    MatchResult
        ``score``: mean ``exp(-d^2 / (2 sigma^2))`` over the query points, ``d`` the distance
        to the nearest reference point; ``covariance``: the inverse Gauss-Newton information
        of the residuals (point-to-point ones for ``"point_to_point"``, else point-to-line)
        with the search window as a prior; ``ok=False`` (pose = guess) with fewer than
        ``config.min_points`` hits or final pairs.
    """
    return refine(LineCloud.from_points(reference), query, guess, config)


def refine(lines: LineCloud, query: np.ndarray, guess: np.ndarray,
           config: ScanMatchConfig) -> MatchResult:
    """:func:`icp_refine` against a prepared :class:`LineCloud` (reused across queries)."""
    guess = np.asarray(guess, dtype=float).reshape(3)
    q = usable_hits(query, config.max_range)
    if len(q) < config.min_points or len(lines) < config.min_points:
        return failed(guess, config)
    # (iterations, linearisation, residuals per pair)
    iterate, linearise, per_pair = {"open3d": (_open3d_icp, _linearise, 1),
                                    "point_to_point": (_point_to_point, _linearise_points, 2)
                                    }.get(config.icp, (_point_to_line, _linearise, 1))
    pose, iterations = iterate(lines, q, guess, config)
    hessian, residuals, weights = linearise(lines, q, pose, config)
    if len(residuals) < per_pair * config.min_points:
        return failed(guess, config)
    covariance = _covariance(hessian, residuals, weights, config)
    nearest = lines.tree.query(se2.transform_points(pose, q))[0]
    score = float(np.mean(np.exp(-nearest**2 / (2.0 * config.sigma**2))))
    return MatchResult(pose, covariance, score, True, iterations)


def _pairs(lines: LineCloud, q: np.ndarray, pose: np.ndarray, config: ScanMatchConfig
           ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The query points at ``pose`` (K, 2) that have a reference point within
    ``icp_max_distance``, the index (K,) of their nearest one, and the distance (K,), m."""
    p = se2.transform_points(pose, q)
    dist, idx = lines.tree.query(p, distance_upper_bound=config.icp_max_distance)
    pair = np.isfinite(dist)
    return p[pair], idx[pair], dist[pair]


def _cauchy_weights(residuals: np.ndarray, sigma: float) -> np.ndarray:
    """Cauchy (IRLS) weights ``1 / (1 + (r / sigma)^2)`` of residuals or distances (K,), m."""
    return 1.0 / (1.0 + (residuals / sigma) ** 2)


def _linearise(lines: LineCloud, q: np.ndarray, pose: np.ndarray, config: ScanMatchConfig
               ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Point-to-line residuals ``e`` (K,) of the gated pairs at ``pose``, their Cauchy
    weights (K,), and ``[J^T W J | J^T W e]`` (3, 4) for ``J`` the Jacobian in (x, y, theta)."""
    p, idx, _ = _pairs(lines, q, pose, config)
    n = lines.normals[idx]
    e = np.einsum("ij,ij->i", n, p - lines.points[idx])
    arm = p - pose[:2]
    jac = np.column_stack([n[:, 0], n[:, 1], n[:, 1] * arm[:, 0] - n[:, 0] * arm[:, 1]])
    w = _cauchy_weights(e, config.sigma)
    system = (jac * w[:, None]).T @ np.column_stack([jac, e])
    return system, e, w


def _linearise_points(lines: LineCloud, q: np.ndarray, pose: np.ndarray,
                      config: ScanMatchConfig) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """As :func:`_linearise` for the point-to-point residuals: ``e`` (2K,) the x and y
    offsets of the gated pairs, their Cauchy weights (2K,) from the pair distance, and
    ``[J^T W J | J^T W e]`` (3, 4)."""
    p, idx, dist = _pairs(lines, q, pose, config)
    e = (p - lines.points[idx]).reshape(-1)
    arm = p - pose[:2]
    ones, zeros = np.ones(len(p)), np.zeros(len(p))
    jac = np.stack([np.column_stack([ones, zeros, -arm[:, 1]]),
                    np.column_stack([zeros, ones, arm[:, 0]])], axis=1).reshape(-1, 3)
    w = np.repeat(_cauchy_weights(dist, config.sigma), 2)
    system = (jac * w[:, None]).T @ np.column_stack([jac, e])
    return system, e, w


def _point_to_point(lines: LineCloud, q: np.ndarray, guess: np.ndarray,
                    config: ScanMatchConfig) -> tuple[np.ndarray, int]:
    """Point-to-point iterations: pair each query point with its nearest reference point
    within ``icp_max_distance``, then move by the weighted closed-form rigid fit of the pairs
    (Arun et al. 1987), Cauchy weights of scale ``sigma`` on the pair distance."""
    pose = guess.copy()
    for iteration in range(1, config.icp_iterations + 1):
        p, idx, dist = _pairs(lines, q, pose, config)
        if len(p) < 3:
            return pose, iteration
        step = rigid_fit(p, lines.points[idx], _cauchy_weights(dist, config.sigma))
        pose = se2.compose(step, pose)
        if np.all(np.abs(step) < CONVERGED_STEP):
            return pose, iteration
    return pose, config.icp_iterations


def rigid_fit(source: np.ndarray, target: np.ndarray, weights: np.ndarray) -> np.ndarray:
    """The rigid motion ``(x, y, theta)`` (3,) minimising ``sum w_k |T(source_k) -
    target_k|^2`` (Arun, Huang & Blostein 1987, in 2D: the angle of the weighted
    cross-covariance).

    Parameters
    ----------
    source, target : ndarray, shape (K, 2)
        Paired points, metres.
    weights : ndarray, shape (K,)
        Non-negative, not all zero.
    """
    w = weights / weights.sum()
    ms, mt = w @ source, w @ target
    s, t = source - ms, target - mt
    cross = (w[:, None] * s).T @ t
    theta = np.arctan2(cross[0, 1] - cross[1, 0], cross[0, 0] + cross[1, 1])
    c, sn = np.cos(theta), np.sin(theta)
    return np.array([mt[0] - (c * ms[0] - sn * ms[1]), mt[1] - (sn * ms[0] + c * ms[1]), theta])


def _point_to_line(lines: LineCloud, q: np.ndarray, guess: np.ndarray,
                   config: ScanMatchConfig) -> tuple[np.ndarray, int]:
    """Gauss-Newton point-to-line iterations (Low 2004 linearisation), re-pairing each step."""
    pose = guess.copy()
    for iteration in range(1, config.icp_iterations + 1):
        system, e, _ = _linearise(lines, q, pose, config)
        if len(e) < 3:
            return pose, iteration
        hessian, gradient = system[:, :3], system[:, 3]
        damping = 1e-9 * max(np.trace(hessian), 1.0)
        step = -np.linalg.solve(hessian + damping * np.eye(3), gradient)
        pose = pose + step
        pose[2] = se2.wrap_angle(pose[2])
        if np.all(np.abs(step) < CONVERGED_STEP):
            return pose, iteration
    return pose, config.icp_iterations


def _covariance(system: np.ndarray, e: np.ndarray, w: np.ndarray,
                config: ScanMatchConfig) -> np.ndarray:
    """``inv(J^T W J / s^2 + prior^-1)``: ``s^2`` the weighted residual variance (at least
    ``(resolution / 10)^2``), the prior the search window."""
    dof = max(w.sum() - 3.0, 1.0)
    variance = max(float(w @ e**2) / dof, (config.resolution / 10.0) ** 2)
    info = system[:, :3] / variance + np.linalg.inv(window_covariance(config))
    cov = np.linalg.inv(info)
    return 0.5 * (cov + cov.T)


def _open3d_icp(lines: LineCloud, q: np.ndarray, guess: np.ndarray,
                config: ScanMatchConfig) -> tuple[np.ndarray, int]:
    """open3d point-to-plane ICP (Cauchy loss, scale ``sigma``) on the points lifted to
    z = 0, the target carrying the in-plane normals of ``lines``; one iteration per call so
    that the iterations can be counted. Falls back to point-to-point if a step ever leaves
    the plane."""
    o3d = require("open3d")
    reg = o3d.pipelines.registration
    source = o3d.geometry.PointCloud(o3d.utility.Vector3dVector(_lift(q)))
    target = o3d.geometry.PointCloud(o3d.utility.Vector3dVector(_lift(lines.points)))
    target.normals = o3d.utility.Vector3dVector(_lift(lines.normals))
    one_step = reg.ICPConvergenceCriteria(max_iteration=1)
    method = reg.TransformationEstimationPointToPlane(reg.CauchyLoss(k=config.sigma))
    pose = guess.copy()
    for iteration in range(1, config.icp_iterations + 1):
        t = np.asarray(reg.registration_icp(source, target, config.icp_max_distance,
                                            _matrix4(pose), method, one_step).transformation)
        if not (np.all(np.isfinite(t)) and np.allclose(t[2], [0.0, 0.0, 1.0, 0.0], atol=1e-9)):
            method = reg.TransformationEstimationPointToPoint()
            continue
        new = np.array([t[0, 3], t[1, 3], np.arctan2(t[1, 0], t[0, 0])])
        step = se2.between(pose, new)
        pose = new
        if np.all(np.abs(step) < CONVERGED_STEP):
            return pose, iteration
    return pose, config.icp_iterations


def _lift(points: np.ndarray) -> np.ndarray:
    """(M, 2) -> (M, 3) with z = 0."""
    return np.column_stack([points, np.zeros(len(points))])


def _matrix4(pose: np.ndarray) -> np.ndarray:
    """4x4 homogeneous transform of an SE(2) pose (rotation about z)."""
    m = np.eye(4)
    planar = se2.to_matrix(pose)
    m[:2, :2], m[:2, 3] = planar[:2, :2], planar[:2, 2]
    return m
