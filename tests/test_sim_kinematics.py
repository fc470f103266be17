"""Differential-drive kinematics (eqs. 1–3 of the RBPF/firefly paper), controller, odometry."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

from toolkit import se2
from toolkit.sim import SimulationConfig, get_world, simulate
from toolkit.sim import kinematics as kin

L = 0.4
NO_ODOMETRY_ERROR = dict(wheel_scale_error_left=0.0, wheel_scale_error_right=0.0,
                         wheel_noise=0.0, wheelbase_error=0.0, heading_bias=0.0)


def test_wheel_speeds_follow_eqs_1_and_2():
    v_left, v_right = kin.wheel_speeds(0.5, 2.0, L)
    assert float(v_right) == pytest.approx(0.5 * (2.0 + 0.2))
    assert float(v_left) == pytest.approx(0.5 * (2.0 - 0.2))


@given(omega=st.floats(-3, 3).filter(lambda w: abs(w) > 1e-3), radius=st.floats(-50, 50))
def test_icc_formula_inverts_wheel_speeds(omega, radius):
    radius_back, omega_back = kin.icc_radius_and_rate(*kin.wheel_speeds(omega, radius, L), L)
    assert float(omega_back) == pytest.approx(omega, rel=1e-9, abs=1e-12)
    assert float(radius_back) == pytest.approx(radius, rel=1e-9, abs=1e-9)


def test_icc_special_cases():
    radius, omega = kin.icc_radius_and_rate(0.3, 0.3, L)  # V_l = V_r: straight line
    assert math.isinf(float(radius)) and float(omega) == 0.0
    radius, omega = kin.icc_radius_and_rate(-0.3, 0.3, L)  # V_l = -V_r: rotation in place
    assert float(radius) == 0.0 and float(omega) == pytest.approx(0.6 / L)
    radius, omega = kin.icc_radius_and_rate(0.0, 0.3, L)  # V_l = 0: pivot on the left wheel
    assert float(radius) == pytest.approx(L / 2)


def test_arc_increments_special_cases():
    inc = kin.arc_increments(np.array([0.1, -0.05, 0.0]), np.array([0.1, 0.05, math.pi / 2 * L]), L)
    np.testing.assert_allclose(inc[0], [0.1, 0.0, 0.0], atol=1e-15)  # straight
    np.testing.assert_allclose(inc[1], [0.0, 0.0, 0.1 / L], atol=1e-15)  # in place
    # V_l = 0, quarter turn about the left wheel at (0, l/2): the midpoint ends at (l/2, l/2).
    np.testing.assert_allclose(inc[2], [L / 2, L / 2, math.pi / 2], atol=1e-12)


@given(d_left=st.floats(-0.5, 0.5), d_right=st.floats(-0.5, 0.5))
def test_arc_increments_rotate_about_the_icc(d_left, d_right):
    """The closed form equals rotating the pose by ω dt about ICC = (0, R) (start at origin)."""
    radius, dtheta = (float(v) for v in kin.icc_radius_and_rate(d_left, d_right, L))
    inc = kin.arc_increments(np.array([d_left]), np.array([d_right]), L)[0]
    assert inc[2] == pytest.approx(dtheta, abs=1e-12)
    if abs(dtheta) > 1e-6:
        c, s = math.cos(dtheta), math.sin(dtheta)
        expected = np.array([[c, -s], [s, c]]) @ np.array([0.0, -radius]) + np.array([0.0, radius])
        np.testing.assert_allclose(inc[:2], expected, atol=1e-9)


def test_heading_bias_adds_rotation_per_metre():
    inc = kin.arc_increments(np.array([0.2, -0.2]), np.array([0.2, -0.2]), L, heading_bias=0.01)
    np.testing.assert_allclose(inc[:, 2], [0.002, 0.002])


@pytest.fixture(scope="module")
def office_drive():
    cfg = SimulationConfig()
    world = get_world("office-loop", 0)
    return world, cfg, kin.follow_path(world.waypoints, world.start_pose, cfg)


def test_controller_visits_every_waypoint(office_drive):
    world, cfg, drive = office_drive
    poses = kin.true_poses(drive, world.start_pose, cfg.wheelbase)
    dist = np.linalg.norm(world.waypoints[:, None, :] - poses[None, :, :2], axis=2).min(axis=1)
    assert np.all(dist <= cfg.waypoint_tolerance + 1e-6)
    assert np.linalg.norm(poses[-1, :2] - world.waypoints[-1]) <= cfg.waypoint_tolerance + 1e-6


def test_controller_limits_and_turns_in_place(office_drive):
    _, cfg, drive = office_drive
    v = 0.5 * (drive.d_left + drive.d_right) / cfg.dt
    omega = (drive.d_right - drive.d_left) / (cfg.wheelbase * cfg.dt)
    assert v.max() <= cfg.max_speed + 1e-12 and np.abs(omega).max() <= cfg.max_turn_rate + 1e-12
    in_place = (drive.d_left == -drive.d_right) & (drive.d_left != 0)
    assert in_place.sum() > 50  # rotations in place at the corners: V_l = -V_r


def test_log_steps_every_distance_or_angle():
    cfg = SimulationConfig()
    log = simulate("office-loop", 0)
    inc = log.reference.increments()
    step = np.hypot(inc[:, 0], inc[:, 1])
    assert step.max() <= cfg.step_distance + cfg.max_speed * cfg.dt + 1e-9
    assert np.abs(inc[:, 2]).max() <= cfg.step_angle + cfg.max_turn_rate * cfg.dt + 1e-9
    # Every step but the last was triggered by one of the two thresholds.
    triggered = (step >= cfg.step_distance - 0.01) | (np.abs(inc[:, 2]) >= cfg.step_angle - 0.02)
    assert triggered[:-1].all()
    ticks = log.stamps / cfg.dt
    np.testing.assert_allclose(ticks, np.round(ticks), atol=1e-6)
    assert np.all(np.diff(log.stamps) > 0)


@pytest.mark.parametrize("world", ["office-loop", "long-corridor"])
def test_zero_noise_odometry_equals_true_increments(world):
    log = simulate(world, 3, SimulationConfig(**NO_ODOMETRY_ERROR))
    np.testing.assert_allclose(log.odometry, log.reference.increments(), atol=1e-9)
    np.testing.assert_allclose(log.dead_reckoning().poses[:, :2], log.reference.xy, atol=1e-7)


def test_measured_wheel_travel_has_scale_error_and_travel_proportional_noise():
    """d_meas = d (1 + e) + n with n ~ N(0, k^2 |d|) per wheel and time step."""
    d = np.full(200_000, 0.01)
    drive = kin.Drive(d_left=d, d_right=-4 * d, step_ticks=np.array([0, len(d)]), dt=0.05)
    cfg = SimulationConfig(wheel_scale_error_left=0.01, wheel_scale_error_right=-0.02,
                           wheel_noise=0.004)
    left, right = kin.measure_wheels(drive, cfg, np.random.default_rng(0))
    assert np.mean(left / d) == pytest.approx(1.01, abs=1e-3)
    assert np.mean(right / (-4 * d)) == pytest.approx(0.98, abs=1e-3)
    assert np.std(left - 1.01 * d) == pytest.approx(0.004 * np.sqrt(0.01), rel=0.02)
    assert np.std(right + 4 * 0.98 * d) == pytest.approx(0.004 * np.sqrt(0.04), rel=0.02)
    again = kin.measure_wheels(drive, cfg, np.random.default_rng(0))
    assert np.array_equal(left, again[0]) and np.array_equal(right, again[1])


def test_systematic_errors_scale_as_defined():
    """Equal wheel and wheelbase scale errors scale distances by (1 + e), angles not at all."""
    e = 0.02
    cfg = SimulationConfig(**{**NO_ODOMETRY_ERROR, "wheel_scale_error_left": e,
                              "wheel_scale_error_right": e, "wheelbase_error": e})
    log = simulate("office-loop", 0, cfg)
    true = log.reference.increments()
    np.testing.assert_allclose(log.odometry[:, :2], (1 + e) * true[:, :2], atol=1e-9)
    np.testing.assert_allclose(log.odometry[:, 2], true[:, 2], atol=1e-9)


def test_heading_bias_accumulates_per_metre():
    bias = 0.002
    cfg = SimulationConfig(**{**NO_ODOMETRY_ERROR, "heading_bias": bias})
    log = simulate("office-loop", 0, cfg)
    extra = se2.wrap_angle(log.odometry[:, 2] - log.reference.increments()[:, 2]).sum()
    assert extra == pytest.approx(bias * log.reference.path_length(), rel=2e-3)


@pytest.mark.parametrize("world, bound", [("office-loop", 8.0), ("long-corridor", 40.0)])
@pytest.mark.parametrize("seed", [0, 1, 2])
def test_default_odometry_drifts_but_boundedly(world, bound, seed):
    log = simulate(world, seed)
    error = np.linalg.norm(log.dead_reckoning().xy - log.reference.xy, axis=1)
    assert 0.3 < error[-1] < bound
    assert error.max() < bound
    heading = se2.wrap_angle(log.dead_reckoning().poses[:, 2] - log.reference.poses[:, 2])
    assert np.abs(heading).max() < 0.5
