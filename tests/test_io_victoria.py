"""Tests of the Victoria Park reader: gtsam's real file and small synthetic files."""

from __future__ import annotations

import numpy as np
import pytest

from toolkit.errors import LogFormatError
from toolkit.io import read_victoria_park
from toolkit.io.victoria import polar_with_covariance

SYNTHETIC = """\
ODOMETRY 0 1 1.0 0.0 0.1 0.01 0 0 0.02 0 0.003
LANDMARK 1 2 3.0 4.0 0.4 0.1 0.2
ODOMETRY 1 3 0.5 0.1 -0.2 0.01 0.001 0.002 0.02 0.004 0.003
LANDMARK 3 2 -1.0 2.0 0.3 0 0.3
LANDMARK 1 7 0.0 -2.0 0.1 0 0.1
ODOMETRY 3 4 0.2 0.0 0.0 0.01 0 0 0.02 0 0.003
"""


@pytest.fixture()
def victoria_path():
    gtsam = pytest.importorskip("gtsam")
    return gtsam.findExampleDataFile("victoria_park.txt")


def test_real_file_structure(victoria_path):
    log = read_victoria_park(victoria_path)
    assert len(log) == 6969 and log.odometry.shape == (6968, 3)
    assert log.scans is None and log.reference is None
    np.testing.assert_allclose(log.odometry[0], [0.000985144, -3.63222e-10, -1.54136e-06])
    cov = log.metadata.extra["odometry_covariance"]
    np.testing.assert_allclose(cov[0], np.diag([1e-4, 4e-6, 4e-6]))
    marks = log.landmarks
    assert len(marks) == 3640 and len(np.unique(marks.ids)) == 151
    assert np.all(np.diff(marks.step) >= 0)
    # First sighting: "LANDMARK 4 5 11.5387 -3.2007 0.4 0 0.4", pose id 4 is step 4.
    assert marks.step[0] == 4 and marks.ids[0] == 5
    assert marks.ranges[0] == pytest.approx(np.hypot(11.5387, -3.2007))
    assert marks.bearings[0] == pytest.approx(np.arctan2(-3.2007, 11.5387))
    np.testing.assert_allclose(marks.covariance[0], np.diag([0.4, 0.4 / marks.ranges[0] ** 2]),
                               atol=1e-15)
    assert np.isfinite(log.dead_reckoning().poses).all()


def test_real_file_matches_gtsam_load2d(victoria_path):
    gtsam = pytest.importorskip("gtsam")
    log = read_victoria_park(victoria_path)
    factors, _ = gtsam.load2D(victoria_path)
    pose_ids = log.metadata.extra["pose_ids"]
    between, sightings = [], []
    for i in range(factors.size()):
        factor = factors.at(i)
        kind = type(factor).__name__
        (between if kind == "BetweenFactorPose2" else sightings).append(factor)
    assert len(between) == len(log.odometry) and len(sightings) == len(log.landmarks)
    np.testing.assert_array_equal([f.keys() for f in between],
                                  np.column_stack([pose_ids[:-1], pose_ids[1:]]))
    odo = np.array([[f.measured().x(), f.measured().y(), f.measured().theta()] for f in between])
    np.testing.assert_allclose(odo, log.odometry, atol=1e-12)
    # gtsam keeps file order; ours is sorted by step (stable), identical here.
    keys = np.array([[f.keys()[0], gtsam.Symbol(f.keys()[1]).index()] for f in sightings])
    np.testing.assert_array_equal(keys, np.column_stack([pose_ids[log.landmarks.step],
                                                         log.landmarks.ids]))
    rb = np.array([[f.measured().range(), f.measured().bearing().theta()] for f in sightings])
    np.testing.assert_allclose(rb[:, 0], log.landmarks.ranges, rtol=1e-12)
    np.testing.assert_allclose(rb[:, 1], log.landmarks.bearings, atol=1e-12)
    # gtsam's range sigma is sqrt(cxx) too; its bearing sigma is a heuristic, ours propagated.
    range_sigma = np.array([f.noiseModel().sigmas()[1] for f in sightings])
    np.testing.assert_allclose(range_sigma, np.sqrt(log.landmarks.covariance[:, 0, 0]))


def test_synthetic_file_steps_ids_and_sorting(tmp_path):
    path = tmp_path / "vp.txt"
    path.write_text(SYNTHETIC)
    log = read_victoria_park(path)
    np.testing.assert_array_equal(log.metadata.extra["pose_ids"], [0, 1, 3, 4])
    np.testing.assert_allclose(log.stamps, [0, 1, 2, 3])
    np.testing.assert_allclose(log.odometry[1], [0.5, 0.1, -0.2])
    cov = log.metadata.extra["odometry_covariance"][1]
    np.testing.assert_allclose(cov, [[0.01, 0.001, 0.002], [0.001, 0.02, 0.004],
                                     [0.002, 0.004, 0.003]])
    marks = log.landmarks
    np.testing.assert_array_equal(marks.step, [1, 1, 2])  # the late sighting from pose 1 moves up
    np.testing.assert_array_equal(marks.ids, [2, 7, 2])
    np.testing.assert_allclose(marks.ranges, [5.0, 2.0, np.sqrt(5.0)])
    np.testing.assert_allclose(marks.bearings, [np.arctan2(4, 3), -np.pi / 2, np.arctan2(2, -1)])
    np.testing.assert_array_equal(marks.at_step(1), [0, 1])


def test_polar_covariance_matches_numerical_jacobian():
    rng = np.random.default_rng(11)
    xy = rng.uniform(-20, 20, (30, 2))
    a = rng.normal(0, 0.5, (30, 2, 2))
    cov_xy = a @ np.swapaxes(a, 1, 2) + 0.01 * np.eye(2)
    _, _, cov_rb = polar_with_covariance(xy, cov_xy)
    eps = 1e-6

    def polar(p):
        return np.array([np.hypot(p[0], p[1]), np.arctan2(p[1], p[0])])

    for point, cov, got in zip(xy, cov_xy, cov_rb):
        jac = np.column_stack([(polar(point + d) - polar(point - d)) / (2 * eps)
                               for d in np.eye(2) * eps])
        np.testing.assert_allclose(got, jac @ cov @ jac.T, rtol=1e-6, atol=1e-12)
        np.testing.assert_array_equal(got, got.T)


@pytest.mark.parametrize(
    "bad, words",
    [
        ("ODOMETRY 1 2 0.1 0 0 0.01 0 0 0.02 0", ("truncated",)),
        ("ODOMETRY 1 2 0.1 0 x 0.01 0 0 0.02 0 0.003", ("non-numeric", "'x'")),
        ("ODOMETRY 5 6 0.1 0 0 0.01 0 0 0.02 0 0.003", ("chain",)),
        ("ODOMETRY 1 0 0.1 0 0 0.01 0 0 0.02 0 0.003", ("chain",)),
        ("LANDMARK 9 2 1.0 1.0 0.4 0 0.4", ("unknown pose 9",)),
        ("LANDMARK 1 2 0.0 0.0 0.4 0 0.4", ("zero range",)),
        ("LANDMARK 1 2 1.0 1.0 0.4 0", ("truncated",)),
        ("POSE 1 2 3", ("unknown record",)),
    ],
)
def test_malformed_line_names_file_and_line(tmp_path, bad, words):
    path = tmp_path / "bad.txt"
    path.write_text(f"ODOMETRY 0 1 1.0 0.0 0.1 0.01 0 0 0.02 0 0.003\n\n{bad}\n")
    with pytest.raises(LogFormatError) as info:
        read_victoria_park(path)
    assert info.value.line == 3 and str(info.value).startswith(f"{path}:3: ")
    for word in words:
        assert word in str(info.value)


def test_empty_file_names_the_file(tmp_path):
    path = tmp_path / "empty.txt"
    path.write_text("\n# nothing\n")
    with pytest.raises(LogFormatError) as info:
        read_victoria_park(path)
    assert info.value.line is None and str(path) in str(info.value)
