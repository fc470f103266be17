"""Landmark map metrics: count, alignment with the trajectory, one-to-one matching, radius."""

import numpy as np
import pytest

from evaluation.landmarks import landmark_metrics, reference_landmarks
from toolkit.types import Log, LogMetadata, Trajectory


def _log(ref_landmarks, key="landmarks_true"):
    poses = np.column_stack([np.linspace(0, 9, 10), np.zeros(10), np.zeros(10)])
    return Log(np.arange(10.0), np.tile([1.0, 0.0, 0.0], (9, 1)),
               LogMetadata("t", "simulated", extra={key: ref_landmarks}),
               reference=Trajectory(np.arange(10.0), poses))


def test_rigidly_moved_estimate_scores_zero_after_alignment():
    ref = np.array([[1.0, 2.0], [5.0, -1.0], [8.0, 3.0]])
    log = _log(ref.tolist())
    angle, shift = 0.4, np.array([3.0, -2.0])
    rot = np.array([[np.cos(angle), -np.sin(angle)], [np.sin(angle), np.cos(angle)]])
    est_poses = log.reference.poses.copy()
    est_poses[:, :2] = est_poses[:, :2] @ rot.T + shift
    est_poses[:, 2] += angle
    m = landmark_metrics(log, Trajectory(log.stamps, est_poses), ref[::-1] @ rot.T + shift)
    assert m["landmark_count"] == 3 and m["landmarks_matched"] == 3
    assert m["landmark_rmse"] == pytest.approx(0.0, abs=1e-9)


def test_far_and_duplicate_landmarks_do_not_match():
    ref = np.array([[1.0, 2.0], [5.0, -1.0]])
    log = _log(ref.tolist(), key="reference_landmarks")
    est = np.array([[1.3, 2.0], [1.2, 2.1], [20.0, 20.0]])  # a duplicate and a stray one
    m = landmark_metrics(log, log.reference, est, match_radius=1.0)
    assert m["landmark_count"] == 3 and m["landmarks_matched"] == 1
    assert m["landmark_rmse"] == pytest.approx(np.hypot(0.2, 0.1))


def test_without_reference_landmarks_only_the_count():
    log = _log([])
    del log.metadata.extra["landmarks_true"]
    assert reference_landmarks(log) is None
    assert landmark_metrics(log, log.reference, np.zeros((4, 2))) == {"landmark_count": 4.0}
