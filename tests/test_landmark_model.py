"""The range-bearing model, its inverse and the motion model: Jacobians against finite
differences."""

import numpy as np
import pytest

from toolkit import se2
from toolkit.landmarks import model

POSE = np.array([1.2, -0.7, 0.9])
LANDMARKS = np.array([[4.0, 1.0], [-2.0, 3.5], [1.5, -6.0]])


def _numeric_jacobian(f, x, eps=1e-6):
    """Central differences of f (returning an array) at x, bearing rows wrapped."""
    cols = []
    for i in range(len(x)):
        step = np.zeros_like(x)
        step[i] = eps
        diff = f(x + step) - f(x - step)
        cols.append(diff / (2 * eps))
    return np.stack(cols, axis=-1)


def test_observe_inverts_inverse_observation():
    z = model.observe(POSE, LANDMARKS)
    np.testing.assert_allclose(model.inverse_observation(POSE, z), LANDMARKS, atol=1e-12)


def test_observation_jacobians_match_finite_differences():
    h_pose, h_lm = model.observation_jacobians(POSE, LANDMARKS)
    for j, lm in enumerate(LANDMARKS):
        num_pose = _numeric_jacobian(lambda p: model.observe(p, lm[None])[0], POSE)
        num_lm = _numeric_jacobian(lambda m: model.observe(POSE, m[None])[0], lm)
        np.testing.assert_allclose(h_pose[j], num_pose, atol=1e-7)
        np.testing.assert_allclose(h_lm[j], num_lm, atol=1e-7)


def test_inverse_jacobians_match_finite_differences():
    z = model.observe(POSE, LANDMARKS)
    g_pose, g_z = model.inverse_jacobians(POSE, z)
    for j, zj in enumerate(z):
        num_pose = _numeric_jacobian(lambda p: model.inverse_observation(p, zj[None])[0], POSE)
        num_z = _numeric_jacobian(lambda q: model.inverse_observation(POSE, q[None])[0], zj)
        np.testing.assert_allclose(g_pose[j], num_pose, atol=1e-7)
        np.testing.assert_allclose(g_z[j], num_z, atol=1e-7)


def test_motion_jacobians_match_finite_differences():
    u = np.array([0.4, 0.05, -0.2])
    f, v = model.motion_jacobians(POSE, u)
    np.testing.assert_allclose(f, _numeric_jacobian(lambda p: se2.compose(p, u), POSE), atol=1e-7)
    np.testing.assert_allclose(v, _numeric_jacobian(lambda q: se2.compose(POSE, q), u), atol=1e-7)


def test_batched_observation_equals_one_pose_at_a_time():
    poses = np.array([POSE, [0.0, 0.0, -2.0], [3.0, 1.0, 3.1]])
    lms = np.stack([LANDMARKS, LANDMARKS[::-1], LANDMARKS + 1.0])
    z = model.observe(poses, lms)
    h_pose, h_lm = model.observation_jacobians(poses, lms)
    for i in range(len(poses)):
        np.testing.assert_allclose(z[i], model.observe(poses[i], lms[i]))
        one_pose, one_lm = model.observation_jacobians(poses[i], lms[i])
        np.testing.assert_allclose(h_pose[i], one_pose)
        np.testing.assert_allclose(h_lm[i], one_lm)


@pytest.mark.parametrize("u", [[0.5, 0.0, 0.1], [0.3, 0.2, -0.4], [-0.4, 0.02, 0.05],
                               [0.0, 0.0, 0.0]])
def test_odometry_covariance_is_symmetric_positive_definite(u):
    cov = model.odometry_covariance(np.array(u), (0.005, 0.001, 0.002, 0.0005))
    np.testing.assert_allclose(cov, cov.T)
    assert np.all(np.linalg.eigvalsh(cov) > 0)


def test_odometry_covariance_grows_with_the_motion():
    alphas = (0.005, 0.001, 0.002, 0.0005)
    small = model.odometry_covariance(np.array([0.1, 0.0, 0.0]), alphas)
    large = model.odometry_covariance(np.array([1.0, 0.0, 0.0]), alphas)
    # Straight ahead: translation variance alpha3 trans², heading variance 2 alpha2 trans².
    assert large[0, 0] == pytest.approx(0.002 * 1.0 + 1e-6)
    assert large[2, 2] == pytest.approx(2 * 0.001 * 1.0 + 1e-7)
    assert np.all(np.diag(large) > np.diag(small))
