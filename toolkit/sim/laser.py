"""Sensors: a ray-casting laser scanner and a range-bearing landmark sensor.

Rays are cast against wall segments and pole circles by a numba kernel, never ray by ray in
Python.
"""

from __future__ import annotations

import numba
import numpy as np

from toolkit import se2
from toolkit.sim.config import SimulationConfig
from toolkit.sim.worlds import World
from toolkit.types import LandmarkObservations, Scans

_EPS = 1e-9


@numba.njit(cache=True)
def _cast_kernel(origins: np.ndarray, angles: np.ndarray, segments: np.ndarray,
                 centres: np.ndarray, radius: float) -> np.ndarray:  # pragma: no cover (jit)
    """Nearest hit of every ray: segments by ``p + t d = a + u e`` (2D cross products),
    circles by ``|p + t d − c| = r``; ``inf`` where nothing is hit."""
    out = np.full(len(angles), np.inf)
    for i in range(len(angles)):
        px, py = origins[i, 0], origins[i, 1]
        dx, dy = np.cos(angles[i]), np.sin(angles[i])
        best = np.inf
        for j in range(len(segments)):
            ex, ey = segments[j, 2] - segments[j, 0], segments[j, 3] - segments[j, 1]
            denom = dx * ey - dy * ex
            if abs(denom) <= _EPS:
                continue
            wx, wy = segments[j, 0] - px, segments[j, 1] - py
            t = (wx * ey - wy * ex) / denom
            u = (wx * dy - wy * dx) / denom
            if _EPS < t < best and 0.0 <= u <= 1.0:
                best = t
        for j in range(len(centres)):
            qx, qy = px - centres[j, 0], py - centres[j, 1]
            b = qx * dx + qy * dy
            disc = b * b - (qx * qx + qy * qy - radius * radius)
            if disc >= 0.0:
                t = -b - np.sqrt(disc)
                if _EPS < t < best:
                    best = t
        out[i] = best
    return out


def cast_rays(origins: np.ndarray, angles: np.ndarray, segments: np.ndarray,
              centres: np.ndarray | None = None, radius: float = 0.0) -> np.ndarray:
    """Distance from each origin along its direction to the first wall or pole.

    Parameters
    ----------
    origins : ndarray, shape (R, 2)
        Ray origins, metres.
    angles : ndarray, shape (R,)
        Ray directions in the world frame, radians.
    segments : ndarray, shape (S, 4)
        Walls ``(x0, y0, x1, y1)``, metres.
    centres : ndarray, shape (L, 2), optional
        Pole centres, metres.
    radius : float
        Pole radius, metres.

    Returns
    -------
    ndarray, shape (R,)
        Metres; ``inf`` where the ray hits nothing.
    """
    origins = np.ascontiguousarray(origins, dtype=float).reshape(-1, 2)
    angles = np.ascontiguousarray(angles, dtype=float).reshape(-1)
    if len(origins) != len(angles):
        raise ValueError(f"{len(origins)} ray origins for {len(angles)} angles")
    segments = np.ascontiguousarray(segments, dtype=float).reshape(-1, 4)
    centres = np.zeros((0, 2)) if centres is None else centres
    centres = np.ascontiguousarray(centres, dtype=float).reshape(-1, 2)
    return _cast_kernel(origins, angles, segments, centres, float(radius))


def beam_angles(cfg: SimulationConfig) -> np.ndarray:
    """Beam angles in the robot frame, shape (B,): from ``-fov/2``, counter-clockwise."""
    half = 0.5 * cfg.field_of_view
    return np.linspace(-half, half, cfg.num_beams)


def simulate_scans(poses: np.ndarray, world: World, cfg: SimulationConfig,
                   rng: np.random.Generator) -> Scans:
    """Laser scans taken from ``poses``, with Gaussian range noise.

    Parameters
    ----------
    poses : ndarray, shape (N, 3)
        True sensor poses (the laser sits at the axle midpoint).
    world : World
    cfg : SimulationConfig
        ``num_beams``, ``field_of_view``, ``max_range``, ``range_noise``.
    rng : numpy.random.Generator
        The laser stream.

    Returns
    -------
    Scans
        ``ranges`` (N, B); beams without a hit within ``max_range`` store exactly ``max_range``.
    """
    angles = beam_angles(cfg)
    n, b = len(poses), len(angles)
    origins = np.repeat(poses[:, :2], b, axis=0)
    directions = (poses[:, 2:3] + angles[None, :]).reshape(-1)
    true = cast_rays(origins, directions, world.segments, world.landmarks, world.landmark_radius)
    noisy = true.reshape(n, b) + cfg.range_noise * rng.standard_normal((n, b))
    ranges = np.where(noisy < cfg.max_range, np.maximum(noisy, 0.0), cfg.max_range)
    return Scans(ranges=ranges, angles=angles, max_range=cfg.max_range)


def visible_landmarks(
    poses: np.ndarray, world: World, cfg: SimulationConfig
) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """Landmarks in range, in the laser's field of view and not hidden behind a wall.

    Parameters
    ----------
    poses : ndarray, shape (N, 3)
    world : World
    cfg : SimulationConfig

    Returns
    -------
    step, ids : ndarray of int, shape (M,)
        Sorted by step, then by landmark id.
    ranges, bearings : ndarray, shape (M,)
        True range (metres, to the pole centre) and bearing (radians, robot frame).
    """
    rel = world.landmarks[None, :, :] - poses[:, None, :2]
    ranges = np.hypot(rel[..., 0], rel[..., 1])
    world_angle = np.arctan2(rel[..., 1], rel[..., 0])
    bearings = se2.wrap_angle(world_angle - poses[:, 2:3])
    candidate = (ranges <= cfg.landmark_max_range) & (np.abs(bearings) <= cfg.field_of_view / 2)
    step, ids = np.nonzero(candidate)  # row-major: sorted by step, then id
    to_wall = cast_rays(poses[step, :2], world_angle[step, ids], world.segments)
    seen = to_wall > ranges[step, ids]
    step, ids = step[seen], ids[seen]
    return step, ids, ranges[step, ids], bearings[step, ids]


def observe_landmarks(poses: np.ndarray, world: World, cfg: SimulationConfig,
                      rng: np.random.Generator) -> LandmarkObservations:
    """Noisy range-bearing observations of the visible landmarks.

    Parameters
    ----------
    poses : ndarray, shape (N, 3)
        True poses.
    world : World
    cfg : SimulationConfig
        ``landmark_max_range``, ``landmark_range_noise``, ``landmark_bearing_noise``.
    rng : numpy.random.Generator
        The landmark stream.

    Returns
    -------
    LandmarkObservations
        Sorted by step; ``ids`` are the true landmark indices; covariance
        ``diag(σ_r², σ_b²)`` per observation.
    """
    step, ids, ranges, bearings = visible_landmarks(poses, world, cfg)
    noise = rng.standard_normal((2, len(step)))
    sigma_r, sigma_b = cfg.landmark_range_noise, cfg.landmark_bearing_noise
    covariance = np.zeros((len(step), 2, 2))
    covariance[:, 0, 0], covariance[:, 1, 1] = sigma_r**2, sigma_b**2
    return LandmarkObservations(
        step=step,
        ranges=np.maximum(ranges + sigma_r * noise[0], 0.0),
        bearings=se2.wrap_angle(bearings + sigma_b * noise[1]),
        ids=ids,
        covariance=covariance,
    )
