"""Data association: χ² gate, nearest neighbour, joint compatibility (JCBB), tentative landmarks."""

import numpy as np
import pytest

from backends.ekf.state import LandmarkEkf
from backends.ekf.tentative import TentativeLandmarks
from toolkit.landmarks import association, model


def test_gate_is_the_chi2_quantile():
    assert association.gate(0.99) == pytest.approx(9.2103, abs=1e-4)
    assert association.gate(0.95, dof=4) == pytest.approx(9.4877, abs=1e-4)


def test_nearest_neighbour_picks_the_closest_and_rejects_an_outlier():
    d2 = np.array([[0.5, 4.0, 30.0],      # closest: landmark 0
                   [6.0, 1.0, 25.0],      # closest: landmark 1
                   [40.0, 50.0, 60.0]])   # outside the gate of every landmark: unpaired
    np.testing.assert_array_equal(association.nearest_neighbour(d2, 9.21), [0, 1, -1])


def test_nearest_neighbour_gives_each_landmark_one_observation():
    # Both observations are nearest to landmark 0; the closer pair wins, the other takes 1.
    d2 = np.array([[2.0, 5.0], [1.0, 8.0]])
    np.testing.assert_array_equal(association.nearest_neighbour(d2, 9.21), [1, 0])


def test_nearest_neighbour_with_no_landmarks():
    np.testing.assert_array_equal(association.nearest_neighbour(np.zeros((3, 0)), 9.0), [-1] * 3)


def _ambiguous_filter():
    """Two landmarks 0.6 m apart, seen after a pose error that shifts both by 0.5 m in y."""
    ekf = LandmarkEkf(np.zeros(3))
    r = np.diag([0.01**2, np.radians(0.5) ** 2])
    truth = np.array([[5.0, 0.0], [5.0, 0.6]])
    ekf.augment(model.observe(np.zeros(3), truth), np.stack([r, r]))
    # Inflate the robot's y uncertainty: its pose is really (0, 0.5, 0).
    P = ekf.P
    P[1, 1] += 0.3**2
    return ekf, truth, r


def test_jcbb_resolves_what_nearest_neighbour_gets_wrong():
    ekf, truth, r = _ambiguous_filter()
    true_pose = np.array([0.0, 0.5, 0.0])
    z = model.observe(true_pose, truth)
    rs = np.stack([r, r])
    z_hat, hph = ekf.innovation_covariances()
    nu = z[:, None, :] - z_hat[None]
    d2 = association.mahalanobis_sq(nu, hph[None] + rs[:, None])
    nearest = association.nearest_neighbour(d2, association.gate(0.99))
    # Seen from 0.5 m higher, landmark 1 appears where landmark 0 is predicted: nearest
    # neighbour pairs it with landmark 0, and landmark 0's own observation is left over.
    assert nearest[1] == 0 and nearest[0] != 0
    joint = association.joint_compatibility(
        d2 < association.gate(0.99),
        lambda pairs: ekf.joint_d2(np.array([j for _, j in pairs]), z[[i for i, _ in pairs]],
                                   rs[[i for i, _ in pairs]]), 0.99)
    np.testing.assert_array_equal(joint, [0, 1])


def test_jcbb_rejects_an_outlier_among_good_pairs():
    ekf, truth, r = _ambiguous_filter()
    true_pose = np.array([0.0, 0.5, 0.0])
    z = np.vstack([model.observe(true_pose, truth), [[9.0, 1.2]]])  # third: clutter
    rs = np.stack([r, r, r])
    z_hat, hph = ekf.innovation_covariances()
    nu = z[:, None, :] - z_hat[None]
    d2 = association.mahalanobis_sq(nu, hph[None] + rs[:, None])
    joint = association.joint_compatibility(
        d2 < association.gate(0.99),
        lambda pairs: ekf.joint_d2(np.array([j for _, j in pairs]), z[[i for i, _ in pairs]],
                                   rs[[i for i, _ in pairs]]), 0.99)
    np.testing.assert_array_equal(joint, [0, 1, -1])


def test_tentative_landmark_confirmed_after_repeated_sightings_and_forgotten_otherwise():
    cov = np.eye(2)[None] * 0.01
    tent = TentativeLandmarks(confirm_after=3, timeout=5, threshold=association.gate(0.99))
    here, clutter = np.array([[2.0, 1.0]]), np.array([[-4.0, 3.0]])
    assert not tent.observe(0, np.vstack([here, clutter]), np.vstack([cov, cov])).any()
    assert not tent.observe(1, here + 0.02, cov).any()
    assert len(tent) == 2
    assert tent.observe(2, here - 0.01, cov).all()  # third sighting: confirmed, leaves the list
    assert len(tent) == 1
    tent.observe(10, np.zeros((0, 2)), np.zeros((0, 2, 2)))  # clutter not seen for 9 steps
    assert len(tent) == 0
