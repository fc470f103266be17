import numpy as np
from helpers import log_from_reference, random_walk

from backends.odometry import OdometryBackend, OdometryConfig
from evaluation.ate import ate
from toolkit.sim import SimulationConfig, simulate

ZERO_NOISE = dict(wheel_scale_error_left=0.0, wheel_scale_error_right=0.0, wheel_noise=0.0,
                  wheelbase_error=0.0, heading_bias=0.0)


def test_dead_reckoning_is_exact_with_perfect_odometry():
    log = simulate("office-loop", seed=4, config=SimulationConfig(**ZERO_NOISE))
    est = OdometryBackend().run(log, np.random.default_rng(0))
    assert ate(log.reference, est.trajectory).rmse < 1e-9
    np.testing.assert_allclose(est.trajectory.poses[0], log.reference.poses[0])


def test_dead_reckoning_drifts_with_noisy_odometry_and_matches_log_chain():
    log = log_from_reference(random_walk(300), odometry_noise=0.01, seed=1)
    est = OdometryBackend().run(log, np.random.default_rng(0))
    assert ate(log.reference, est.trajectory).rmse > 0.05
    assert est.trajectory == log.dead_reckoning()


def test_start_at_origin_changes_pose_not_ate():
    log = log_from_reference(random_walk(100), odometry_noise=0.01)
    a = OdometryBackend().run(log, np.random.default_rng(0)).trajectory
    b = OdometryBackend(OdometryConfig(start_at_initial_pose=False)).run(
        log, np.random.default_rng(0)).trajectory
    np.testing.assert_allclose(b.poses[0], 0.0)
    assert abs(ate(log.reference, a).rmse - ate(log.reference, b).rmse) < 1e-9
