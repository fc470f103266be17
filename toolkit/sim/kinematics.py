"""Differential-drive kinematics, a waypoint-following controller and the odometry model.

The kinematics are eqs. (1)–(3) of section II of "Optimization of Rao Blackwellized Particle
Filter SLAM using Firefly algorithm" (``../shared/papers/rbpf-firefly-gmapping.md``): two
wheels on a common axis of length ``l`` turn the robot about the Instantaneous Centre of
Curvature (ICC) at distance ``R`` from the axle midpoint,

* (1) ``V_r = ω (R + l/2)``
* (2) ``V_l = ω (R − l/2)``
* (3) ``R = (l/2) (V_l + V_r) / (V_r − V_l)``,  ``ω = (V_r − V_l) / l``.

``V_l = V_r`` is a straight line (``ω = 0``, ``R`` infinite — the paper's text says "zero",
a slip); ``V_l = −V_r`` is a rotation in place (``R = 0``); ``V_l = 0`` pivots about the left
wheel (``R = l/2``). Over a time step with constant wheel speeds the robot moves exactly on
the arc about the ICC, which :func:`arc_increments` integrates in closed form.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from toolkit import se2
from toolkit.errors import SlamkitError
from toolkit.sim.config import SimulationConfig


def wheel_speeds(omega: np.ndarray | float, radius: np.ndarray | float,
                 wheelbase: float) -> tuple[np.ndarray, np.ndarray]:
    """Wheel speeds of a turn about the ICC, eqs. (1)–(2).

    Parameters
    ----------
    omega : float or ndarray
        Rotation rate about the ICC, rad/s.
    radius : float or ndarray
        Signed distance ``R`` from the axle midpoint to the ICC (positive: ICC on the left), m.
    wheelbase : float
        Distance ``l`` between the wheels, metres.

    Returns
    -------
    v_left, v_right : ndarray
        ``V_l = ω (R − l/2)`` and ``V_r = ω (R + l/2)``, m/s.
    """
    omega, radius = np.asarray(omega, dtype=float), np.asarray(radius, dtype=float)
    return omega * (radius - wheelbase / 2), omega * (radius + wheelbase / 2)


def icc_radius_and_rate(v_left: np.ndarray | float, v_right: np.ndarray | float,
                        wheelbase: float) -> tuple[np.ndarray, np.ndarray]:
    """ICC radius and rotation rate from the wheel speeds, eq. (3).

    Parameters
    ----------
    v_left, v_right : float or ndarray
        Wheel speeds ``V_l``, ``V_r``, m/s (or wheel travel over one step, m).
    wheelbase : float
        ``l``, metres.

    Returns
    -------
    radius : ndarray
        ``R = (l/2)(V_l + V_r)/(V_r − V_l)``, metres; ``inf`` where ``V_l == V_r``.
    omega : ndarray
        ``ω = (V_r − V_l)/l``, rad/s (rad, for wheel travel).
    """
    v_left, v_right = np.asarray(v_left, dtype=float), np.asarray(v_right, dtype=float)
    diff = v_right - v_left
    with np.errstate(divide="ignore", invalid="ignore"):
        radius = np.where(diff != 0, 0.5 * wheelbase * (v_left + v_right) / diff, np.inf)
    return radius, diff / wheelbase


def arc_increments(d_left: np.ndarray, d_right: np.ndarray, wheelbase: float,
                   heading_bias: float = 0.0) -> np.ndarray:
    """Exact motion over each time step on the arc about the ICC, in the robot frame.

    Rotating the pose by ``Δθ = ω dt`` about the ICC (eq. 3) moves the axle midpoint by
    ``(R sin Δθ, R (1 − cos Δθ))``; with ``d = R Δθ`` this is written in the form
    ``d · sinc(Δθ/2) · (cos(Δθ/2), sin(Δθ/2))``, which is exact and also holds for the
    straight line (``Δθ = 0``) and the rotation in place (``d = 0``).

    Parameters
    ----------
    d_left, d_right : ndarray, shape (T,)
        Distance each wheel travels in each step (``V dt``), metres.
    wheelbase : float
        ``l``, metres.
    heading_bias : float
        Extra rotation per metre travelled by the axle midpoint, rad/m (odometry model).

    Returns
    -------
    ndarray, shape (T, 3)
        Increments ``(dx, dy, dθ)`` in the frame of the pose at the start of each step.
    """
    d_left, d_right = np.asarray(d_left, dtype=float), np.asarray(d_right, dtype=float)
    d = 0.5 * (d_left + d_right)
    dtheta = (d_right - d_left) / wheelbase + heading_bias * np.abs(d)
    half = 0.5 * dtheta
    chord = d * np.sinc(half / np.pi)  # np.sinc(x) = sin(pi x) / (pi x)
    return np.stack([chord * np.cos(half), chord * np.sin(half), dtheta], axis=-1)


@dataclass(frozen=True, eq=False)
class Drive:
    """What the controller did: wheel travel per time step and the log steps.

    Attributes
    ----------
    d_left, d_right : ndarray, shape (T,)
        True wheel travel in each time step of ``dt`` seconds, metres.
    step_ticks : ndarray of int, shape (N,)
        Time-step index of each log step: log step ``k`` is the pose after
        ``step_ticks[k]`` time steps (``step_ticks[0] == 0``).
    dt : float
        Time step, seconds.
    """

    d_left: np.ndarray
    d_right: np.ndarray
    step_ticks: np.ndarray
    dt: float


def _control(dist: float, alpha: float, cfg: SimulationConfig) -> tuple[float, float]:
    """Linear (m/s) and angular (rad/s) speed towards a target ``dist`` metres away at bearing
    ``alpha`` (rad); neither overshoots the target within one time step."""
    gain = min(cfg.heading_gain, 1.0 / cfg.dt)
    omega = max(-cfg.max_turn_rate, min(cfg.max_turn_rate, gain * alpha))
    if abs(alpha) > cfg.turn_in_place_angle:
        return 0.0, omega  # rotate in place: V_l = -V_r
    return min(cfg.max_speed, dist / cfg.dt) * math.cos(alpha), omega


def follow_path(waypoints: np.ndarray, start: np.ndarray, cfg: SimulationConfig) -> Drive:
    """Drive through ``waypoints`` with a turn-then-go heading controller.

    Each time step converts the commanded ``(v, ω)`` into wheel speeds by eqs. (1)–(2)
    (``V_{r,l} = v ± ω l/2`` with ``v = ω R``) and moves on the ICC arc (scalar twin of
    :func:`arc_increments`). A log step is emitted whenever the robot has travelled
    ``cfg.step_distance`` or turned ``cfg.step_angle`` since the last one, and at the end.

    Parameters
    ----------
    waypoints : ndarray, shape (W, 2)
        Metres; ``waypoints[0]`` is the start position.
    start : ndarray, shape (3,)
        Start pose.
    cfg : SimulationConfig

    Returns
    -------
    Drive
    """
    x, y, theta = (float(v) for v in start)
    half_l, dt = 0.5 * cfg.wheelbase, cfg.dt
    wheels, ticks = [], [0]
    travelled = turned = 0.0
    limit = int(20 * _nominal_duration(waypoints, cfg) / dt) + 1000
    for tx, ty in waypoints[1:]:
        while (dist := math.hypot(tx - x, ty - y)) > cfg.waypoint_tolerance:
            if len(wheels) > limit:
                raise SlamkitError(f"controller did not reach waypoint ({tx:.2f}, {ty:.2f})")
            alpha = float(se2.wrap_angle(math.atan2(ty - y, tx - x) - theta))
            v, omega = _control(dist, alpha, cfg)
            d_l, d_r = (v - omega * half_l) * dt, (v + omega * half_l) * dt
            wheels.append((d_l, d_r))
            d, dth = 0.5 * (d_l + d_r), (d_r - d_l) / cfg.wheelbase
            chord = d * (math.sin(0.5 * dth) / (0.5 * dth) if dth != 0.0 else 1.0)
            x += chord * math.cos(theta + 0.5 * dth)
            y += chord * math.sin(theta + 0.5 * dth)
            theta += dth
            travelled, turned = travelled + abs(d), turned + abs(dth)
            if travelled >= cfg.step_distance or turned >= cfg.step_angle:
                ticks.append(len(wheels))
                travelled = turned = 0.0
    if ticks[-1] != len(wheels):
        ticks.append(len(wheels))
    wheel_arr = np.array(wheels, dtype=float).reshape(-1, 2)
    return Drive(wheel_arr[:, 0].copy(), wheel_arr[:, 1].copy(), np.array(ticks), dt)


def _nominal_duration(waypoints: np.ndarray, cfg: SimulationConfig) -> float:
    length = float(np.linalg.norm(np.diff(waypoints, axis=0), axis=1).sum())
    return length / cfg.max_speed + len(waypoints) * math.pi / cfg.max_turn_rate


def true_poses(drive: Drive, start: np.ndarray, wheelbase: float) -> np.ndarray:
    """Poses after every time step, shape (T + 1, 3), from the true wheel travel."""
    return se2.chain(np.asarray(start, dtype=float),
                     arc_increments(drive.d_left, drive.d_right, wheelbase))


def measure_wheels(drive: Drive, cfg: SimulationConfig,
                   rng: np.random.Generator) -> tuple[np.ndarray, np.ndarray]:
    """Wheel encoder readings: systematic scale error plus random noise.

    ``d_meas = d (1 + e) + n`` with ``n ~ N(0, k² |d|)`` per wheel and time step: the noise
    variance grows with the distance travelled, so the accumulated error does not depend on
    ``dt``.

    Parameters
    ----------
    drive : Drive
    cfg : SimulationConfig
        ``wheel_scale_error_left``, ``wheel_scale_error_right`` (``e``), ``wheel_noise`` (``k``).
    rng : numpy.random.Generator
        The odometry stream.

    Returns
    -------
    d_left, d_right : ndarray, shape (T,)
        Measured wheel travel per time step, metres.
    """
    noise = rng.standard_normal((2, len(drive.d_left)))
    out = []
    for d, scale, n in ((drive.d_left, cfg.wheel_scale_error_left, noise[0]),
                        (drive.d_right, cfg.wheel_scale_error_right, noise[1])):
        out.append(d * (1.0 + scale) + cfg.wheel_noise * np.sqrt(np.abs(d)) * n)
    return out[0], out[1]


def odometry_increments(drive: Drive, cfg: SimulationConfig,
                        rng: np.random.Generator) -> np.ndarray:
    """Measured motion between consecutive log steps, shape (N − 1, 3).

    The measured wheel travel (:func:`measure_wheels`) is integrated with the same ICC
    kinematics, using the effective wheelbase ``l (1 + wheelbase_error)`` and the heading
    bias (rad per metre), then differenced between log steps in the frame of the earlier one.
    """
    d_left, d_right = measure_wheels(drive, cfg, rng)
    wheelbase = cfg.wheelbase * (1.0 + cfg.wheelbase_error)
    poses = se2.chain(np.zeros(3), arc_increments(d_left, d_right, wheelbase, cfg.heading_bias))
    at_steps = poses[drive.step_ticks]
    return se2.between(at_steps[:-1], at_steps[1:])
