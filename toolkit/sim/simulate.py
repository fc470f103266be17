"""Simulate a laser/odometry/landmark log with exact ground truth in a built-in world."""

from __future__ import annotations

import logging
import time

import numpy as np

from toolkit.sim import kinematics, laser
from toolkit.sim.config import SimulationConfig
from toolkit.sim.worlds import get_world, seed_streams
from toolkit.types import Log, LogMetadata, Trajectory

logger = logging.getLogger(__name__)


def _sensor_description(cfg: SimulationConfig) -> str:
    fov = np.degrees(cfg.field_of_view)
    return (f"simulated SICK LMS-like laser, {cfg.num_beams} beams over {fov:.0f} deg, "
            f"{cfg.max_range:g} m; range-bearing pole sensor, {cfg.landmark_max_range:g} m")


def simulate(world: str, seed: int, config: SimulationConfig | None = None,
             name: str | None = None) -> Log:
    """Drive the robot along the path of ``world`` and record what it measures.

    The same ``(world, seed, config)`` always gives the identical log, bit for bit: ``seed``
    fixes the landmark and waypoint jitter, odometry noise, laser noise and landmark noise,
    each from its own stream (:func:`toolkit.sim.worlds.seed_streams`).

    Parameters
    ----------
    world : str
        One of :func:`toolkit.sim.list_worlds`.
    seed : int
        Dataset seed, ``>= 0``.
    config : SimulationConfig, optional
        Defaults to ``SimulationConfig()``.
    name : str, optional
        Log name for the metadata; defaults to ``world``.

    Returns
    -------
    Log
        ``N`` steps with scans, odometry increments (N − 1, 3), landmark observations, the
        true pose of every step as ``reference`` and ``initial_pose``; the metadata ``extra``
        records ``world``, ``seed``, ``config`` and ``landmarks_true`` (list of ``[x, y]``).

    Raises
    ------
    UnknownNameError
        If ``world`` is not known.
    """
    cfg = config if config is not None else SimulationConfig()
    started = time.perf_counter()
    streams = seed_streams(seed)
    geometry = get_world(world, seed)
    start = geometry.start_pose
    drive = kinematics.follow_path(geometry.waypoints, start, cfg)
    poses = kinematics.true_poses(drive, start, cfg.wheelbase)[drive.step_ticks]
    stamps = drive.step_ticks * cfg.dt
    log = Log(
        stamps=stamps,
        odometry=kinematics.odometry_increments(drive, cfg, streams["odometry"]),
        metadata=LogMetadata(
            name=name or world,
            source="simulated",
            sensor=_sensor_description(cfg),
            extra={
                "world": world,
                "seed": int(seed),
                "config": cfg.model_dump(),
                "landmarks_true": geometry.landmarks.tolist(),
            },
        ),
        scans=laser.simulate_scans(poses, geometry, cfg, streams["laser"]),
        landmarks=laser.observe_landmarks(poses, geometry, cfg, streams["landmarks"]),
        reference=Trajectory(stamps, poses),
        initial_pose=poses[0],
    )
    logger.debug("simulated %s seed %d: %d steps in %.3f s", world, seed, len(log),
                 time.perf_counter() - started)
    return log
