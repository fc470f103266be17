"""Tests of the laser-scan feature extractor (toolkit.landmarks.extract and .segments)."""

from __future__ import annotations

import math

import numpy as np
import pytest
from pydantic import ValidationError

from toolkit.landmarks import segments
from toolkit.landmarks.extract import (
    CLUSTER, CORNER, ExtractorConfig, extract_landmarks, extract_scan,
)
from toolkit.sim import SimulationConfig, simulate
from toolkit.sim.laser import cast_rays
from toolkit.sim.worlds import get_world
from toolkit.types import Scans

MAX_RANGE = 20.0
#: A 6 m x 4 m room, walls (x0, y0, x1, y1) in metres, and its corners.
ROOM = np.array([[0, 0, 6, 0], [6, 0, 6, 4], [6, 4, 0, 4], [0, 4, 0, 0]], dtype=float)
ROOM_CORNERS = np.array([[0, 0], [6, 0], [6, 4], [0, 4]], dtype=float)
#: 1-degree beams over 360 degrees, and the SICK layout of the CARMEN logs (180 x 1 degree).
RING = np.radians(np.arange(-180.0, 180.0, 1.0))
SICK = np.radians(np.arange(-90.0, 90.0, 1.0))
#: From (2, 1.5) the corner (0, 0) lies straight behind this heading: on the ring's seam.
SEAM_HEADING = math.atan2(-1.5, -2.0) + math.pi


def ray_cast(pose, angles, walls=ROOM, posts=None, radius=0.0, noise=0.0, seed=0):
    """Ranges (B,) of a scan from ``pose`` (x, y, theta); no-returns stored as MAX_RANGE."""
    pose = np.asarray(pose, dtype=float)
    origins = np.tile(pose[:2], (len(angles), 1))
    r = cast_rays(origins, angles + pose[2], walls, posts, radius)
    r = r + noise * np.random.default_rng(seed).standard_normal(len(r))
    return np.where(np.isfinite(r) & (r < MAX_RANGE), r, MAX_RANGE)


def features(pose, ranges, angles, config=None, max_range=MAX_RANGE):
    """World-frame positions (K, 2) and kinds (K,) of the features of one scan."""
    r, b, kinds = extract_scan(ranges, angles, max_range, config or ExtractorConfig())
    x, y, theta = pose
    return np.column_stack([x + r * np.cos(b + theta), y + r * np.sin(b + theta)]), kinds


def distance_to_nearest(expected, found):
    """For each expected point (E, 2), the distance to the nearest found point (metres)."""
    if len(found) == 0:
        return np.full(len(expected), np.inf)
    return np.linalg.norm(expected[:, None] - found[None], axis=-1).min(axis=1)


@pytest.mark.parametrize("pose", [(2.0, 1.5, 0.3), (4.5, 3.0, -2.0), (2.0, 1.5, SEAM_HEADING)])
def test_rectangle_room_gives_its_four_corners(pose):
    xy, kinds = features(pose, ray_cast(pose, RING), RING)
    assert np.all(kinds == CORNER)
    assert len(xy) == 4
    assert np.all(distance_to_nearest(ROOM_CORNERS, xy) < 0.02)


def test_half_scan_finds_the_corners_in_view():
    pose = (1.5, 1.0, 0.0)  # looking along +x: (6, 0) and (6, 4) ahead, (0, *) behind
    xy, kinds = features(pose, ray_cast(pose, SICK), SICK)
    assert np.all(kinds == CORNER)
    assert len(xy) == 2
    assert np.all(distance_to_nearest(ROOM_CORNERS[1:3], xy) < 0.02)


@pytest.mark.parametrize("seed", range(5))
def test_noisy_room_still_gives_the_corners(seed):
    pose = (2.5, 1.8, 0.7)
    xy, kinds = features(pose, ray_cast(pose, RING, noise=0.01, seed=seed), RING)
    corners = xy[kinds == CORNER]
    assert len(corners) == 4
    assert np.all(distance_to_nearest(ROOM_CORNERS, corners) < 0.05)


POST = np.array([[3.0, 3.0]])


def test_post_in_front_of_a_wall_is_a_cluster_at_its_centre():
    pose = (1.5, 1.0, 0.2)
    ranges = ray_cast(pose, RING, posts=POST, radius=0.1)
    xy, kinds = features(pose, ranges, RING)
    assert np.sum(kinds == CLUSTER) == 1
    assert np.linalg.norm(xy[kinds == CLUSTER][0] - POST[0]) < 0.03
    assert np.all(distance_to_nearest(ROOM_CORNERS, xy[kinds == CORNER]) < 0.02)


def test_cluster_without_radius_correction_is_the_centroid_of_its_hits():
    pose = (1.5, 1.0, 0.2)
    with_post = ray_cast(pose, RING, posts=POST, radius=0.1)
    on_post = with_post < ray_cast(pose, RING) - 1e-6
    a = RING[on_post] + pose[2]
    hits = np.column_stack([pose[0] + with_post[on_post] * np.cos(a),
                            pose[1] + with_post[on_post] * np.sin(a)])
    config = ExtractorConfig(cluster_radius_correction=False, corners=False)
    xy, kinds = features(pose, with_post, RING, config)
    assert list(kinds) == [CLUSTER]
    np.testing.assert_allclose(xy[0], hits.mean(axis=0), atol=1e-9)


def test_switches_turn_each_kind_off():
    pose = (1.5, 1.0, 0.2)
    ranges = ray_cast(pose, RING, posts=POST, radius=0.1)
    _, no_corners = features(pose, ranges, RING, ExtractorConfig(corners=False))
    _, no_clusters = features(pose, ranges, RING, ExtractorConfig(clusters=False))
    assert list(no_corners) == [CLUSTER]
    assert len(no_clusters) == 4 and np.all(no_clusters == CORNER)


def test_small_cluster_behind_its_neighbours_is_no_cluster():
    pose = (3.0, 2.0, 0.0)  # a 0.1 m slot in a wall 1 m ahead shows 0.3 m of the far wall
    walls = np.vstack([ROOM, [[4.0, -1.0, 4.0, 1.95], [4.0, 2.05, 4.0, 5.0]]])
    ranges = ray_cast(pose, SICK, walls)
    through = ranges > 2.5
    assert 2 <= np.sum(through & (np.abs(SICK) < 0.2)) <= 8  # the far fragment is small
    _, kinds = features(pose, ranges, SICK)
    assert not np.any(kinds == CLUSTER)
    # the same fragment with the slot's edges pushed back is in front of them: a cluster
    ranges[np.flatnonzero(through)[[0, -1]] + [-1, 1]] = MAX_RANGE
    _, kinds = features(pose, ranges, SICK)
    assert np.sum(kinds == CLUSTER) == 1


@pytest.mark.parametrize("noise", [0.0, 0.01])
def test_straight_wall_gives_no_feature(noise):
    wall = np.array([[-10.0, 2.0, 10.0, 2.0]])
    ranges = ray_cast((0.0, 0.0, 0.0), SICK, wall, noise=noise)
    r, _, _ = extract_scan(ranges, SICK, MAX_RANGE, ExtractorConfig())
    assert len(r) == 0


def test_no_return_beams_give_nothing():
    r, b, kinds = extract_scan(np.full(len(RING), MAX_RANGE), RING, MAX_RANGE, ExtractorConfig())
    assert len(r) == len(b) == len(kinds) == 0
    beyond = np.full(len(RING), MAX_RANGE + 5.0)  # readings past the no-return value
    assert len(extract_scan(beyond, RING, MAX_RANGE, ExtractorConfig())[0]) == 0


def test_config_max_range_ignores_farther_beams():
    ranges = ray_cast((3.0, 2.0, 0.0), RING)  # every wall at least 2 m away
    assert len(extract_scan(ranges, RING, MAX_RANGE, ExtractorConfig(max_range=1.9))[0]) == 0
    assert len(extract_scan(ranges, RING, MAX_RANGE, ExtractorConfig(max_range=5.0))[0]) == 4


@pytest.mark.parametrize("field, value", [
    ("break_distance", -0.1), ("break_ratio", -0.1), ("split_distance", -0.01),
    ("min_segment_points", 1), ("min_segment_length", -0.2), ("corner_min_angle", -0.5),
    ("corner_min_angle", 2.0), ("corner_max_gap", -0.3), ("cluster_max_size", -0.3),
    ("cluster_min_points", 0), ("max_range", -1.0), ("range_sigma", -0.05),
    ("bearing_sigma", 0.0),
])
def test_config_rejects_bad_thresholds(field, value):
    with pytest.raises(ValidationError, match=field):
        ExtractorConfig(**{field: value})


def test_config_is_strict_and_frozen():
    with pytest.raises(ValidationError):
        ExtractorConfig(split_dist=0.1)
    config = ExtractorConfig()
    with pytest.raises(ValidationError):
        config.split_distance = 0.1
    assert ExtractorConfig(**config.model_dump()) == config


def test_extract_scan_rejects_bad_input():
    config = ExtractorConfig()
    with pytest.raises(ValueError, match="shape"):
        extract_scan(np.ones(5), RING, MAX_RANGE, config)
    with pytest.raises(ValueError, match="increasing"):
        extract_scan(np.ones(len(RING)), RING[::-1], MAX_RANGE, config)


def test_extract_landmarks_flattens_all_scans():
    poses = [(2.0, 1.5, 0.3), (4.5, 3.0, -2.0), (1.5, 1.0, 0.2)]
    ranges = np.stack([ray_cast(p, RING, posts=POST, radius=0.1) for p in poses[:2]]
                      + [np.full(len(RING), MAX_RANGE), ray_cast(poses[2], RING, posts=POST,
                                                                 radius=0.1)])
    config = ExtractorConfig(range_sigma=0.03, bearing_sigma=0.02)
    obs = extract_landmarks(Scans(ranges, RING, MAX_RANGE), config)
    assert np.all(np.diff(obs.step) >= 0)
    assert np.all(obs.ids == -1)
    np.testing.assert_allclose(obs.covariance, np.broadcast_to(np.diag([0.03**2, 0.02**2]),
                                                               (len(obs), 2, 2)))
    for k, row in enumerate(ranges):
        r, b, _ = extract_scan(row, RING, MAX_RANGE, config)
        idx = obs.at_step(k)
        np.testing.assert_array_equal(obs.ranges[idx], r)
        np.testing.assert_array_equal(obs.bearings[idx], b)
    assert len(obs.at_step(2)) == 0 and len(obs.at_step(3)) == 5


def test_simulated_office_features_lie_on_poles_and_wall_ends():
    log = simulate("office-loop", 1, SimulationConfig())
    world = get_world("office-loop", 1)
    ends = np.vstack([world.segments[:, :2], world.segments[:, 2:]])
    poles, corners = [], []
    for step in range(0, len(log), 5):
        pose = log.reference.poses[step]
        xy, kinds = features(pose, log.scans.ranges[step], log.scans.angles,
                             max_range=log.scans.max_range)
        poles.append(distance_to_nearest(xy[kinds == CLUSTER], world.landmarks))
        corners.append(distance_to_nearest(xy[kinds == CORNER], ends))
    poles, corners = np.concatenate(poles), np.concatenate(corners)
    assert len(poles) > len(log) // 5 and len(corners) > len(log) // 10
    assert np.mean(poles < 0.1) > 0.95 and np.median(poles) < 0.04
    assert np.mean(corners < 0.1) > 0.8 and np.median(corners) < 0.02


def test_split_fit_and_corner_of_an_l_shape():
    t = np.linspace(0.0, 1.0, 11)
    points = np.vstack([np.column_stack([t, np.zeros(11)]),
                        np.column_stack([np.ones(10), t[1:]])])  # (0,0)-(1,0)-(1,1)
    pieces = segments.split(points, 0.01)
    assert pieces == [(0, 10), (10, 20)]
    assert segments.merge(points, pieces, 0.01) == pieces
    lines = segments.fit_lines(points, np.array([0, 10]), np.array([10, 20]))
    np.testing.assert_allclose(lines.direction, [[1, 0], [0, 1]], atol=1e-9)
    np.testing.assert_allclose(lines.length, [1.0, 1.0], atol=1e-9)
    corner = segments.corners(lines, np.array([0]), np.array([1]), math.radians(35), 0.3)
    np.testing.assert_allclose(corner, [[1.0, 0.0]], atol=1e-9)
    assert len(segments.corners(lines, np.array([0]), np.array([1]), 1.6, 0.3)) == 0
