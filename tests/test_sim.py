"""The simulator's public API: worlds, determinism, metadata and configuration."""

from __future__ import annotations

import numpy as np
import pydantic
import pytest

from toolkit.errors import ConfigError, UnknownNameError
from toolkit.sim import SimulationConfig, get_world, list_worlds, simulate
from toolkit.types import Log


def _arrays(log: Log) -> dict[str, np.ndarray]:
    obs = log.landmarks
    return {
        "stamps": log.stamps, "odometry": log.odometry, "ranges": log.scans.ranges,
        "angles": log.scans.angles, "reference": log.reference.poses,
        "initial_pose": log.initial_pose, "obs_step": obs.step, "obs_ranges": obs.ranges,
        "obs_bearings": obs.bearings, "obs_ids": obs.ids, "obs_cov": obs.covariance,
    }


@pytest.fixture(scope="module")
def office() -> Log:
    return simulate("office-loop", 0)


def test_worlds_are_listed():
    assert {"office-loop", "long-corridor"} <= set(list_worlds())


@pytest.mark.parametrize("world, steps, length", [("office-loop", (400, 600), (80, 120)),
                                                  ("long-corridor", (700, 1000), (180, 230))])
def test_world_sizes(world, steps, length):
    log, geometry = simulate(world, 0), get_world(world, 0)
    assert steps[0] <= len(log) <= steps[1]
    assert length[0] <= log.reference.path_length() <= length[1]
    assert 30 <= len(geometry.landmarks) <= 60
    assert geometry.segments.shape[1] == 4 and len(geometry.segments) > 20


@pytest.mark.parametrize("world", ["office-loop", "long-corridor"])
def test_path_closes_its_loop(world):
    xy = simulate(world, 0).reference.xy
    start_part, end_part = xy[: len(xy) // 10], xy[-len(xy) // 20:]
    assert np.linalg.norm(xy[-1] - xy[0]) < 10.0
    gap = np.linalg.norm(start_part[:, None] - end_part[None], axis=2).min()
    assert gap < 0.3  # the end revisits the start
    # Between start and end it goes far away: a real loop, not a back-and-forth.
    assert np.linalg.norm(xy - xy[0], axis=1).max() > 20.0


def test_same_seed_gives_identical_log(office):
    again = simulate("office-loop", 0)
    for key, value in _arrays(office).items():
        assert np.array_equal(value, _arrays(again)[key]), key
    assert office.metadata == again.metadata


def test_different_seed_changes_noise_not_walls(office):
    other = simulate("office-loop", 1)
    for key in ("odometry", "reference"):
        assert not np.array_equal(_arrays(office)[key][:50], _arrays(other)[key][:50]), key
    w0, w1 = get_world("office-loop", 0), get_world("office-loop", 1)
    assert np.array_equal(w0.segments, w1.segments)
    shift = np.linalg.norm(w0.landmarks - w1.landmarks, axis=1)
    assert 0 < shift.max() < 0.3
    assert 0 < np.abs(w0.waypoints - w1.waypoints).max() < 0.2


def test_noise_streams_are_independent(office):
    louder = simulate("office-loop", 0, SimulationConfig(range_noise=0.05))
    assert np.array_equal(louder.reference.poses, office.reference.poses)
    assert np.array_equal(louder.odometry, office.odometry)
    assert np.array_equal(louder.landmarks.ranges, office.landmarks.ranges)
    assert not np.array_equal(louder.scans.ranges, office.scans.ranges)


def test_global_random_state_is_untouched():
    np.random.seed(123)
    before = np.random.get_state()[1].copy()
    simulate("office-loop", 2)
    assert np.array_equal(np.random.get_state()[1], before)


def test_ground_truth_and_metadata(office):
    geometry = get_world("office-loop", 0)
    assert office.metadata.name == "office-loop" and office.metadata.source == "simulated"
    assert "181 beams" in office.metadata.sensor
    extra = office.metadata.extra
    assert extra["world"] == "office-loop" and extra["seed"] == 0
    assert SimulationConfig(**extra["config"]) == SimulationConfig()
    np.testing.assert_array_equal(np.array(extra["landmarks_true"]), geometry.landmarks)
    np.testing.assert_array_equal(office.initial_pose, office.reference.poses[0])
    np.testing.assert_allclose(office.initial_pose, geometry.start_pose, atol=1e-12)
    np.testing.assert_array_equal(office.stamps, office.reference.stamps)
    assert office.odometry.shape == (len(office) - 1, 3)
    assert simulate("office-loop", 0, name="my-run").metadata.name == "my-run"


def test_unknown_world_suggests_closest():
    with pytest.raises(UnknownNameError, match="did you mean 'office-loop'"):
        simulate("ofice-loop", 0)
    with pytest.raises(UnknownNameError, match="long-corridor"):
        get_world("long-coridor")


def test_negative_seed_is_a_config_error():
    with pytest.raises(ConfigError):
        simulate("office-loop", -1)


def test_config_rejects_misspelled_and_out_of_range_fields():
    with pytest.raises(pydantic.ValidationError, match="rang_noise"):
        SimulationConfig(rang_noise=0.02)
    with pytest.raises(pydantic.ValidationError):
        SimulationConfig(range_noise=-0.01)
    with pytest.raises(pydantic.ValidationError):
        SimulationConfig(dt=0.0)


def test_every_config_field_is_described():
    for name, field in SimulationConfig.model_fields.items():
        assert field.description, name
