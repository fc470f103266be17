"""The batch landmark smoother (gtsam LM) and the Victoria Park reference it provides: accuracy
on a simulated loop with exact ground truth, the factor graph's noise models, the errors, the
real Victoria Park file, and the registered dataset that carries the solution as its reference."""

from __future__ import annotations

import time

import numpy as np
import pytest
from pydantic import ValidationError

from evaluation.ate import ate
from toolkit import se2
from toolkit.config.experiment import GtsamDataset, dataset_spec
from toolkit.datasets import SMOOTHED_REFERENCE_SOURCE, load_dataset, registered_datasets
from toolkit.errors import ConfigError
from toolkit.io import read_victoria_park
from toolkit.landmarks.smoother import (
    PRIOR_SIGMAS, build_landmark_graph, initial_values, odometry_covariance, smooth_landmark_log,
)
from toolkit.sim import SimulationConfig, simulate
from toolkit.types import LandmarkObservations, Log

gtsam = pytest.importorskip("gtsam")
X, L = gtsam.symbol_shorthand.X, gtsam.symbol_shorthand.L


@pytest.fixture(scope="module")
def sim_log() -> Log:
    """The office loop, seed 1: 505 steps, 1058 sightings of 30 landmarks with true ids."""
    return simulate("office-loop", 1, SimulationConfig())


@pytest.fixture(scope="module")
def sim_solution(sim_log):
    return smooth_landmark_log(sim_log)


@pytest.fixture(scope="module")
def victoria_path() -> str:
    return gtsam.findExampleDataFile("victoria_park.txt")


@pytest.fixture(scope="module")
def victoria(victoria_path):
    """Victoria Park read and smoothed once (iSAM2 pass and LM, about 5 s here)."""
    log = read_victoria_park(victoria_path)
    return log, smooth_landmark_log(log)


def _with_landmarks(log: Log, **changes) -> Log:
    marks = log.landmarks
    fields = dict(step=marks.step, ranges=marks.ranges, bearings=marks.bearings, ids=marks.ids,
                  covariance=marks.covariance)
    fields.update(changes)
    return Log(log.stamps, log.odometry, log.metadata, landmarks=LandmarkObservations(**fields),
               reference=log.reference, initial_pose=log.initial_pose)


def test_smoothed_trajectory_beats_dead_reckoning(sim_log, sim_solution):
    dead = ate(sim_log.reference, sim_log.dead_reckoning(), align="none").rmse
    smoothed = ate(sim_log.reference, sim_solution.trajectory, align="none").rmse
    aligned = ate(sim_log.reference, sim_solution.trajectory, align="se2").rmse
    assert dead > 1.0  # the comparison needs drift to mean something
    assert smoothed < 0.25 and smoothed < dead / 10  # measured 0.10 m vs 2.94 m
    assert aligned < 0.12  # measured 0.057 m (dead reckoning 0.78 m)


def test_landmarks_close_to_the_true_ones(sim_log, sim_solution):
    np.testing.assert_array_equal(sim_solution.landmark_ids, np.unique(sim_log.landmarks.ids))
    true = np.asarray(sim_log.metadata.extra["landmarks_true"])[sim_solution.landmark_ids]
    err = np.linalg.norm(sim_solution.landmark_xy - true, axis=1)
    assert err.mean() < 0.12 and err.max() < 0.35  # measured 0.075 m mean, 0.21 m max


def test_solution_bookkeeping(sim_log, sim_solution):
    assert sim_solution.final_error <= sim_solution.initial_error
    assert 1 <= sim_solution.iterations <= 100 and 0 < sim_solution.seconds < 10
    assert len(sim_solution.trajectory) == len(sim_log)
    np.testing.assert_array_equal(sim_solution.trajectory.stamps, sim_log.stamps)
    # The tight prior keeps pose 0 at the log's initial pose (and the result in its frame).
    np.testing.assert_allclose(sim_solution.trajectory.poses[0], sim_log.initial_pose, atol=1e-5)


def test_both_initialisations_reach_the_same_optimum(sim_log, sim_solution):
    from_odometry = smooth_landmark_log(sim_log, initialisation="odometry")
    assert from_odometry.final_error < from_odometry.initial_error / 10  # 1.1e5 -> 689
    assert from_odometry.final_error == pytest.approx(sim_solution.final_error, rel=1e-6)
    np.testing.assert_allclose(from_odometry.trajectory.poses, sim_solution.trajectory.poses,
                               atol=1e-4)
    with pytest.raises(ValueError, match="initialisation"):
        smooth_landmark_log(sim_log, initialisation="guess")


def test_unknown_landmark_id_raises(sim_log):
    ids = sim_log.landmarks.ids.copy()
    ids[7] = -1
    with pytest.raises(ValueError, match=r"known landmark ids: 1 of 1058 .* id -1"):
        smooth_landmark_log(_with_landmarks(sim_log, ids=ids))


def test_log_without_landmarks_raises(sim_log):
    bare = Log(sim_log.stamps, sim_log.odometry, sim_log.metadata)
    with pytest.raises(ValueError, match="needs landmark observations"):
        smooth_landmark_log(bare)


def test_graph_order_and_noise_models(sim_log):
    # A correlated (range, bearing) covariance, so a missing reorder cannot pass.
    cov_rb = np.broadcast_to([[0.04, 0.003], [0.003, 0.002]], (len(sim_log.landmarks), 2, 2))
    log = _with_landmarks(sim_log, covariance=cov_rb)
    sigmas = (0.1, 0.07, 0.03)
    graph = build_landmark_graph(log, odometry_covariance(log, sigmas))
    n, m = len(log), len(log.landmarks)
    assert graph.size() == 1 + (n - 1) + m
    prior = graph.at(0)
    assert type(prior).__name__ == "PriorFactorPose2" and prior.keys() == [X(0)]
    np.testing.assert_allclose(prior.noiseModel().sigmas(), PRIOR_SIGMAS)
    between = graph.at(1 + 17)
    assert type(between).__name__ == "BetweenFactorPose2" and between.keys() == [X(17), X(18)]
    measured = between.measured()
    np.testing.assert_allclose([measured.x(), measured.y(), measured.theta()], log.odometry[17])
    np.testing.assert_allclose(between.noiseModel().covariance(), np.diag(sigmas) ** 2,
                               atol=1e-15)
    sighting = graph.at(n + 5)
    assert type(sighting).__name__ == "BearingRangeFactor2D"
    assert sighting.keys() == [X(int(log.landmarks.step[5])), L(int(log.landmarks.ids[5]))]
    assert sighting.measured().range() == pytest.approx(log.landmarks.ranges[5])
    assert sighting.measured().bearing().theta() == pytest.approx(log.landmarks.bearings[5])
    np.testing.assert_allclose(sighting.noiseModel().covariance(),
                               [[0.002, 0.003], [0.003, 0.04]], atol=1e-15)  # (bearing, range)


def test_odometry_covariance_from_metadata_is_used(sim_log):
    n = len(sim_log.odometry)
    given = np.broadcast_to([[0.01, 0.002, 0.0], [0.002, 0.02, 0.001], [0.0, 0.001, 0.003]],
                            (n, 3, 3)).copy()
    given[3] *= 2.0
    log = Log(sim_log.stamps, sim_log.odometry, type(sim_log.metadata)(
        name="t", source="test", extra={"odometry_covariance": given}),
        landmarks=sim_log.landmarks, initial_pose=sim_log.initial_pose)
    graph = build_landmark_graph(log, odometry_covariance(log, (1.0, 1.0, 1.0)))
    np.testing.assert_allclose(graph.at(1 + 3).noiseModel().covariance(), given[3], atol=1e-15)
    log.metadata.extra["odometry_covariance"] = given[:-1]
    with pytest.raises(ValueError, match=r"shape \(503, 3, 3\), expected \(504, 3, 3\)"):
        smooth_landmark_log(log)


def test_initial_values_dead_reckoning_and_first_sightings(sim_log):
    values = initial_values(sim_log)
    dead = sim_log.dead_reckoning().poses
    pose = values.atPose2(X(100))
    np.testing.assert_allclose([pose.x(), pose.y(), pose.theta()], dead[100], atol=1e-12)
    marks = sim_log.landmarks
    for landmark in np.unique(marks.ids)[:5].tolist():
        first = np.flatnonzero(marks.ids == landmark)[0]
        r, b = marks.ranges[first], marks.bearings[first]
        expected = se2.transform_points(dead[marks.step[first]], [[r * np.cos(b), r * np.sin(b)]])
        np.testing.assert_allclose(values.atPoint2(L(landmark)), expected[0], atol=1e-9)


def test_victoria_park_smooths(victoria):
    log, solution = victoria
    assert len(solution.trajectory) == len(log) == 6969
    assert len(solution.landmark_ids) == 151 and solution.landmark_xy.shape == (151, 2)
    # Measured: the iSAM2 pass gives 3266, LM 3173.49. LM from dead reckoning stops at 2.55e5,
    # and LM from the EKF-SLAM (known ids) solution also reaches 3173.49.
    assert solution.final_error < 3200 and solution.final_error <= solution.initial_error
    assert np.isfinite(solution.trajectory.poses).all()
    # The landmarks lie in the park (a few hundred metres across), not scattered by divergence.
    assert np.abs(solution.landmark_xy).max() < 1000


def test_registered_victoria_park_has_the_smoothed_reference(victoria, tmp_path):
    entry = registered_datasets()["victoria-park"]
    spec = dataset_spec(entry.spec)
    assert isinstance(spec, GtsamDataset) and spec.reference == "smoothed"
    first = load_dataset(spec, tmp_path)
    assert first.reference is not None and len(first.reference) == len(first)
    _, direct = victoria
    assert first.reference == direct.trajectory
    extra = first.metadata.extra
    assert extra["reference_source"] == SMOOTHED_REFERENCE_SOURCE
    assert extra["reference_landmark_ids"] == direct.landmark_ids.tolist()
    np.testing.assert_allclose(extra["reference_landmarks"], direct.landmark_xy)
    assert extra["reference_seconds"] > 0
    start = time.perf_counter()
    second = load_dataset(spec, tmp_path)
    assert time.perf_counter() - start < 2.0  # cached per file: no second smoothing
    second.reference.poses[:] = 0.0  # logs do not share the cached arrays
    assert first.reference == direct.trajectory


def test_smoothed_reference_on_a_pose_graph_names_the_field(tmp_path):
    spec = GtsamDataset(name="w100", file="w100.graph", reference="smoothed")
    with pytest.raises(ConfigError, match=r"'w100'.*reference.*landmark log"):
        load_dataset(spec, tmp_path)
    assert GtsamDataset(name="w100", file="w100.graph").reference == "none"
    with pytest.raises(ValidationError):
        GtsamDataset(name="vp", file="victoria_park.txt", reference="ground-truth")
