"""The ``ekf`` backend: closes a simulated loop with landmarks, same seed same result, storage
variants agree, landmark management, clear errors."""

import numpy as np
import pytest

from backends.ekf import EkfBackend, EkfConfig
from backends.ekf.state import LandmarkEkf
from evaluation.ate import ate
from toolkit.errors import ConfigError
from toolkit.landmarks import model
from toolkit.sim import SimulationConfig, simulate


@pytest.fixture(scope="module")
def office():
    return simulate("office-loop", 1, SimulationConfig())


def _ate(log, config):
    est = EkfBackend(config).run(log, np.random.default_rng(0))
    return ate(log.reference, est.trajectory).rmse, est


@pytest.mark.parametrize("association, bound", [("known", 0.25), ("nearest", 0.35),
                                                ("jcbb", 0.35)])
def test_ekf_closes_the_office_loop_far_better_than_odometry(office, association, bound):
    odometry = ate(office.reference, office.dead_reckoning()).rmse  # 0.777 m
    error, est = _ate(office, EkfConfig(association=association))
    assert error < bound and error < odometry / 2.2  # measured 0.134 / 0.233 / 0.229 m
    true = np.asarray(office.metadata.extra["landmarks_true"])
    assert 25 <= est.diagnostics["landmarks"] <= len(true) + 3  # 30 / 29 / 29 of 35 (5 unseen)


def test_known_ids_put_each_landmark_near_its_true_position(office):
    _, est = _ate(office, EkfConfig(association="known"))
    true = np.asarray(office.metadata.extra["landmarks_true"])[est.diagnostics["landmark_ids"]]
    # The map is in the frame of the log's initial pose, like the reference.
    assert np.median(np.linalg.norm(est.landmarks - true, axis=1)) < 0.3


def test_same_seed_same_result_and_storages_agree(office):
    log = office.head(200)
    a = EkfBackend(EkfConfig()).run(log, np.random.default_rng(3))
    b = EkfBackend(EkfConfig()).run(log, np.random.default_rng(4))  # the EKF draws nothing
    c = EkfBackend(EkfConfig(storage="preallocate", capacity=60)).run(log, np.random.default_rng(3))
    np.testing.assert_array_equal(a.trajectory.poses, b.trajectory.poses)
    np.testing.assert_allclose(a.trajectory.poses, c.trajectory.poses, atol=1e-9)
    np.testing.assert_allclose(a.landmarks, c.landmarks, atol=1e-9)


def test_sparse_update_equals_filterpys(office):
    log = office.head(250)
    a = EkfBackend(EkfConfig()).run(log, np.random.default_rng(0))
    b = EkfBackend(EkfConfig(update="sparse")).run(log, np.random.default_rng(0))
    np.testing.assert_allclose(a.trajectory.poses, b.trajectory.poses, atol=1e-9)
    np.testing.assert_allclose(a.landmarks, b.landmarks, atol=1e-9)
    assert a.diagnostics["mean_nis_per_dof"] == pytest.approx(b.diagnostics["mean_nis_per_dof"])


def test_preallocated_capacity_overflow_names_the_field(office):
    with pytest.raises(ValueError, match="capacity"):
        EkfBackend(EkfConfig(storage="preallocate", capacity=3)).run(
            office.head(200), np.random.default_rng(0))


def test_known_association_without_ids_is_a_config_error(office):
    with pytest.raises(ConfigError, match="association 'known'"):
        EkfBackend(EkfConfig(association="known", landmark_source="scans")).run(
            office.head(20), np.random.default_rng(0))


def test_landmarks_from_scans_on_a_log_without_scans_is_a_config_error(office):
    no_scans = office.head(20)
    no_scans.scans = None
    with pytest.raises(ConfigError, match="landmark_source"):
        EkfBackend(EkfConfig(landmark_source="scans")).run(no_scans, np.random.default_rng(0))


def test_ekf_on_extracted_features_runs_and_beats_odometry(office):
    odometry = ate(office.reference, office.dead_reckoning()).rmse
    error, est = _ate(office, EkfConfig(landmark_source="scans"))
    assert est.diagnostics["observations"] > 0 and est.diagnostics["landmarks"] > 10
    assert error < odometry


def test_augment_and_remove_keep_the_covariance_consistent():
    ekf = LandmarkEkf(np.array([0.0, 0.0, 0.3]))
    r = np.diag([0.05**2, np.radians(1) ** 2])
    ekf.predict(np.array([1.0, 0.0, 0.1]), np.diag([0.01, 0.01, 0.001]))
    z = np.array([[3.0, 0.2], [5.0, -0.4], [2.0, 1.0]])
    ekf.augment(z, np.stack([r, r, r]))
    assert ekf.dim == 9
    np.testing.assert_allclose(ekf.landmarks(), model.inverse_observation(ekf.pose, z))
    assert np.all(np.linalg.eigvalsh(ekf.P) > -1e-12)
    kept_block = ekf.P[np.ix_([0, 1, 2, 7, 8], [0, 1, 2, 7, 8])].copy()
    ekf.remove(np.array([0, 1]))
    assert ekf.n == 1
    np.testing.assert_allclose(ekf.P, kept_block)
    np.testing.assert_allclose(ekf.landmarks(), model.inverse_observation(
        ekf.pose, z[2:]))


def test_update_pulls_the_pose_toward_the_observation():
    ekf = LandmarkEkf(np.zeros(3))
    r = np.diag([0.02**2, np.radians(0.5) ** 2])
    ekf.augment(np.array([[4.0, 0.0]]), r[None])
    ekf.predict(np.array([1.0, 0.0, 0.0]), np.diag([0.04, 0.04, 1e-6]))
    true_pose = np.array([1.3, 0.0, 0.0])  # the odometry said 1.0
    nis = ekf.update(np.array([0]), model.observe(true_pose, np.array([[4.0, 0.0]])), r[None])
    assert abs(ekf.pose[0] - 1.3) < 0.02 and nis > 1.0


def test_stacked_jacobian_matches_finite_differences_of_the_whole_state():
    ekf = LandmarkEkf(np.array([0.3, -0.2, 0.4]))
    r = np.diag([0.05**2, np.radians(1) ** 2])
    ekf.augment(np.array([[3.0, 0.2], [5.0, -0.4], [2.0, 1.0]]), np.stack([r, r, r]))
    idx = np.array([2, 0, 2])  # a landmark seen twice in one step too
    x0 = ekf.x.copy()

    def h(x):
        return model.observe(x[:3], x[3:].reshape(-1, 2)[idx]).reshape(-1)

    eps = 1e-6
    numeric = np.stack([(h(x0 + eps * e) - h(x0 - eps * e)) / (2 * eps)
                        for e in np.eye(len(x0))], axis=-1)
    np.testing.assert_allclose(ekf.jacobian(idx), numeric, atol=1e-7)
