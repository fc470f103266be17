"""Simulated laser and landmark sensor: ray casting, scan geometry, landmark observations."""

from __future__ import annotations

import math

import numpy as np
import pytest

from toolkit import se2
from toolkit.sim import SimulationConfig, World, get_world, simulate
from toolkit.sim import laser

NO_SENSOR_NOISE = dict(range_noise=0.0, landmark_range_noise=0.0, landmark_bearing_noise=0.0)


def _point_segment_distance(points: np.ndarray, segments: np.ndarray) -> np.ndarray:
    """Distance (M, S) from each point to each segment."""
    a, b = segments[None, :, :2], segments[None, :, 2:]
    ab, ap = b - a, points[:, None, :] - a
    t = np.clip((ap * ab).sum(-1) / (ab * ab).sum(-1), 0.0, 1.0)
    return np.linalg.norm(ap - t[..., None] * ab, axis=-1)


def _segments_cross(p: np.ndarray, q: np.ndarray, segments: np.ndarray) -> np.ndarray:
    """Whether the segments p–q (M, 2) properly cross any wall, shape (M,)."""
    def orient(a, b, c):
        return np.sign((b[..., 0] - a[..., 0]) * (c[..., 1] - a[..., 1])
                       - (b[..., 1] - a[..., 1]) * (c[..., 0] - a[..., 0]))
    p, q = p[:, None, :], q[:, None, :]
    a, b = segments[None, :, :2], segments[None, :, 2:]
    crosses = (orient(p, q, a) * orient(p, q, b) < 0) & (orient(a, b, p) * orient(a, b, q) < 0)
    return crosses.any(axis=1)


def _tiny_world(segments, landmarks=((50.0, 50.0),)) -> World:
    return World("tiny", np.array(segments, float).reshape(-1, 4),
                 np.array(landmarks, float).reshape(-1, 2), np.array([[0.0, 0.0], [1.0, 0.0]]))


def test_cast_rays_hits_walls_and_circles():
    wall = np.array([[2.0, -5.0, 2.0, 5.0]])
    origins = np.zeros((4, 2))
    angles = np.array([0.0, math.pi / 4, math.pi, math.pi / 2])
    out = laser.cast_rays(origins, angles, wall)
    np.testing.assert_allclose(out[:2], [2.0, 2.0 * math.sqrt(2.0)])
    assert np.isinf(out[2:]).all()
    out = laser.cast_rays(np.zeros((1, 2)), np.zeros(1), wall, np.array([[1.0, 0.0]]), 0.25)
    np.testing.assert_allclose(out, [0.75])  # the pole in front of the wall


def test_beam_layout_is_sick_lms():
    cfg = SimulationConfig()
    angles = laser.beam_angles(cfg)
    assert len(angles) == 181 and cfg.max_range == 20.0 and cfg.range_noise == 0.01
    assert angles[0] == pytest.approx(-math.pi / 2) and angles[-1] == pytest.approx(math.pi / 2)
    assert np.all(np.diff(angles) > 0)


def test_beams_without_return_store_exactly_max_range():
    # A wall ahead at 5 m and one behind at 30 m (beyond max range); beams to the sides see nothing.
    world = _tiny_world([[5.0, -1.0, 5.0, 1.0], [30.0, -50.0, 30.0, 50.0]])
    cfg = SimulationConfig()
    poses = np.array([[0.0, 0.0, 0.0], [0.0, 0.0, math.pi]])
    scans = laser.simulate_scans(poses, world, cfg, np.random.default_rng(0))
    edge = math.atan(1 / 5)
    ahead, aside = np.abs(scans.angles) < edge - 0.01, np.abs(scans.angles) > edge + 0.01
    assert np.all(np.abs(scans.ranges[0, ahead] - 5.0 / np.cos(scans.angles[ahead])) < 0.06)
    assert np.all(scans.ranges[0, aside] == cfg.max_range)
    assert np.all(scans.ranges[1:] == cfg.max_range)


@pytest.fixture(scope="module")
def office():
    return simulate("office-loop", 0), get_world("office-loop", 0)


@pytest.mark.parametrize("world_name", ["office-loop", "long-corridor"])
def test_scan_endpoints_lie_on_walls_and_poles(world_name):
    log, world = simulate(world_name, 1), get_world(world_name, 1)
    sigma = SimulationConfig().range_noise
    points = np.concatenate([se2.transform_points(log.reference.poses[k], log.scans.points(k))
                             for k in range(0, len(log), 7)])
    to_wall = _point_segment_distance(points, world.segments).min(axis=1)
    to_pole = np.abs(np.linalg.norm(points[:, None, :] - world.landmarks[None], axis=2)
                     - world.landmark_radius).min(axis=1)
    distance = np.minimum(to_wall, to_pole)
    assert np.median(distance) < 3 * sigma
    assert np.quantile(distance, 0.99) < 5 * sigma
    assert (to_pole < 3 * sigma).sum() > 100  # the poles are seen
    assert log.scans.valid.mean() > 0.5
    assert np.all(log.scans.ranges <= log.scans.max_range)


def test_landmark_observations_reproduce_true_landmarks(office):
    log, world = office
    obs = log.landmarks
    assert np.all(np.diff(obs.step) >= 0) and len(np.unique(obs.ids)) > 0.8 * len(world.landmarks)
    poses = log.reference.poses[obs.step]
    seen = np.stack([poses[:, 0] + obs.ranges * np.cos(poses[:, 2] + obs.bearings),
                     poses[:, 1] + obs.ranges * np.sin(poses[:, 2] + obs.bearings)], axis=1)
    error = np.linalg.norm(seen - world.landmarks[obs.ids], axis=1)
    assert np.median(error) < 0.1 and error.max() < 0.6
    cfg = SimulationConfig()
    np.testing.assert_allclose(obs.covariance[:, 0, 0], cfg.landmark_range_noise**2)
    np.testing.assert_allclose(obs.covariance[:, 1, 1], cfg.landmark_bearing_noise**2)
    np.testing.assert_array_equal(obs.covariance[:, 0, 1], 0.0)


def test_landmarks_observed_only_in_range_view_and_line_of_sight():
    cfg = SimulationConfig(**NO_SENSOR_NOISE)
    log, world = simulate("office-loop", 0, cfg), get_world("office-loop", 0)
    obs = log.landmarks
    poses = log.reference.poses[obs.step]
    seen = poses[:, :2] + obs.ranges[:, None] * np.stack(
        [np.cos(poses[:, 2] + obs.bearings), np.sin(poses[:, 2] + obs.bearings)], axis=1)
    np.testing.assert_allclose(seen, world.landmarks[obs.ids], atol=1e-9)
    assert obs.ranges.max() <= cfg.landmark_max_range
    assert np.abs(obs.bearings).max() <= cfg.field_of_view / 2
    assert not _segments_cross(poses[:, :2], world.landmarks[obs.ids], world.segments).any()
    # And the converse: every landmark in range and view with a clear line of sight is seen.
    all_steps = np.repeat(np.arange(len(log)), len(world.landmarks))
    all_ids = np.tile(np.arange(len(world.landmarks)), len(log))
    rel = world.landmarks[all_ids] - log.reference.xy[all_steps]
    bearing = se2.wrap_angle(np.arctan2(rel[:, 1], rel[:, 0]) - log.reference.poses[all_steps, 2])
    ok = (np.linalg.norm(rel, axis=1) < cfg.landmark_max_range - 1e-6) & (
        np.abs(bearing) < cfg.field_of_view / 2 - 1e-6)
    ok[ok] &= ~_segments_cross(log.reference.xy[all_steps[ok]], world.landmarks[all_ids[ok]],
                               world.segments)
    observed = set(zip(obs.step.tolist(), obs.ids.tolist()))
    assert set(zip(all_steps[ok].tolist(), all_ids[ok].tolist())) <= observed


def test_wall_hides_landmark():
    cfg = SimulationConfig(**NO_SENSOR_NOISE)
    pose = np.array([[0.0, 0.0, 0.0]])
    open_world = _tiny_world([[0.0, 5.0, 1.0, 5.0]], landmarks=[(3.0, 0.0)])
    walled = _tiny_world([[1.5, -1.0, 1.5, 1.0]], landmarks=[(3.0, 0.0)])
    step, ids, ranges, bearings = laser.visible_landmarks(pose, open_world, cfg)
    assert ids.tolist() == [0] and ranges[0] == pytest.approx(3.0) and bearings[0] == 0.0
    assert len(laser.visible_landmarks(pose, walled, cfg)[0]) == 0
    behind = np.array([[0.0, 0.0, math.pi]])
    assert len(laser.visible_landmarks(behind, open_world, cfg)[0]) == 0
