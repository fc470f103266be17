"""The ``fastslam`` backend: closes a simulated loop, same seed same result, bookkeeping."""

import numpy as np
import pytest
from pydantic import ValidationError

from backends.fastslam import FastSlamBackend, FastSlamConfig
from backends.fastslam.association import pair_observation
from backends.fastslam.particles import LandmarkParticles
from evaluation.ate import ate
from toolkit.errors import ConfigError
from toolkit.landmarks import association, model
from toolkit.sim import SimulationConfig, simulate


@pytest.fixture(scope="module")
def office():
    return simulate("office-loop", 1, SimulationConfig())


def _ate(log, config, seed):
    est = FastSlamBackend(config).run(log, np.random.default_rng(seed))
    return ate(log.reference, est.trajectory).rmse, est


def test_fastslam2_closes_the_office_loop_far_better_than_odometry(office):
    odometry = ate(office.reference, office.dead_reckoning()).rmse  # 0.777 m
    errors = [_ate(office, FastSlamConfig(version=2, particles=30), s)[0] for s in range(3)]
    # Measured 0.377 / 0.428 / 0.090 m (30 particles, nearest neighbour).
    assert max(errors) < odometry / 1.5 and np.mean(errors) < odometry / 2.5


def test_fastslam1_beats_odometry_on_average(office):
    odometry = ate(office.reference, office.dead_reckoning()).rmse
    errors = [_ate(office, FastSlamConfig(version=1, particles=30), s)[0] for s in range(3)]
    assert np.mean(errors) < odometry / 1.5  # measured 0.302 / 0.669 / 0.539 m


def test_same_seed_same_result(office):
    log = office.head(150)
    cfg = FastSlamConfig(particles=20)
    a = FastSlamBackend(cfg).run(log, np.random.default_rng(5))
    b = FastSlamBackend(cfg).run(log, np.random.default_rng(5))
    c = FastSlamBackend(cfg).run(log, np.random.default_rng(6))
    np.testing.assert_array_equal(a.trajectory.poses, b.trajectory.poses)
    np.testing.assert_array_equal(a.landmarks, b.landmarks)
    assert not np.array_equal(a.trajectory.poses, c.trajectory.poses)


def test_jcbb_is_refused_with_the_field_named():
    with pytest.raises(ValidationError, match="association"):
        FastSlamConfig(association="jcbb")


def test_known_association_without_ids_is_a_config_error(office):
    with pytest.raises(ConfigError, match="association 'known'"):
        FastSlamBackend(FastSlamConfig(association="known", landmark_source="scans")).run(
            office.head(5), np.random.default_rng(0))


def test_known_ids_give_every_particle_one_landmark_per_id(office):
    log = office.head(120)
    est = FastSlamBackend(FastSlamConfig(association="known", particles=10)).run(
        log, np.random.default_rng(0))
    assert est.diagnostics["landmarks"] == len(np.unique(log.landmarks.ids))


def test_landmark_update_is_the_kalman_update():
    p = LandmarkParticles(2, np.zeros(3), capacity=2)
    r = np.diag([0.1**2, np.radians(2) ** 2])
    p.add(np.array([0, 1]), np.array([4.0, 0.0]), r, landmark_id=7, quality=1.0)
    np.testing.assert_allclose(p.mu[:, 0], [[4.0, 0.0], [4.0, 0.0]])
    z = np.array([4.2, 0.01])
    pr = pair_observation(p, z, r, -1, False, association.gate(0.99), association.gate(0.9999))
    np.testing.assert_array_equal(pr.cols, [0, 0])
    sig = p.sigma[0, 0].copy()
    h = pr.h_lm[0]
    s = h @ sig @ h.T + r
    gain = sig @ h.T @ np.linalg.inv(s)
    expected = p.mu[0, 0] + gain @ pr.nu[0]
    p.ekf_update(np.array([0]), np.array([0]), pr.nu[:1], pr.h_lm[:1], pr.s_lm[:1])
    np.testing.assert_allclose(p.mu[0, 0], expected)
    np.testing.assert_allclose(p.sigma[0, 0], (np.eye(2) - gain @ h) @ sig, atol=1e-15)
    np.testing.assert_allclose(p.mu[1, 0], [4.0, 0.0])  # the other particle is untouched


def test_far_observation_starts_a_new_landmark_and_slots_grow():
    p = LandmarkParticles(3, np.zeros(3), capacity=1)
    r = np.diag([0.05**2, np.radians(1) ** 2])
    p.add(np.arange(3), np.array([3.0, 0.5]), r, -1, 1.0)
    pr = pair_observation(p, np.array([6.0, -1.0]), r, -1, False, association.gate(0.99),
                          association.gate(0.9999))
    assert pr.new.all() and (pr.cols < 0).all()
    p.add(np.flatnonzero(pr.new), np.array([6.0, -1.0]), r, -1, 1.0)
    assert p.used.shape[1] == 2 and p.counts().tolist() == [2, 2, 2]
    np.testing.assert_allclose(p.mu[0, 1], model.inverse_observation(np.zeros(3),
                                                                     np.array([[6.0, -1.0]]))[0])


def test_resampling_copies_whole_particles():
    p = LandmarkParticles(3, np.zeros(3), capacity=2)
    p.poses[:] = [[0, 0, 0], [1, 1, 1], [2, 2, 2]]
    p.mu[1, 0] = [5.0, 5.0]
    p.used[1, 0] = True
    p.resample(np.array([1, 1, 2]))
    np.testing.assert_array_equal(p.poses[:2], [[1, 1, 1], [1, 1, 1]])
    assert p.used[:2, 0].all() and not p.used[2, 0]
    p.mu[0, 0] = [9.0, 9.0]
    assert p.mu[1, 0].tolist() == [5.0, 5.0]  # copies, not views
