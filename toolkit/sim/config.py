"""Configuration of the simulator: robot, controller, log stepping, odometry and sensors."""

from __future__ import annotations

import math

from pydantic import BaseModel, ConfigDict, Field


class SimulationConfig(BaseModel):
    """Everything :func:`toolkit.sim.simulate` does not take from the world or the seed.

    Defaults describe a Pioneer-like differential-drive robot with a SICK LMS laser. The
    odometry errors follow the spirit of Duckett's GA-SLAM experiments (section IV.A: distances
    and angles within about ±2% of their true values).
    """

    model_config = ConfigDict(extra="forbid")

    # Robot and controller.
    wheelbase: float = Field(0.4, gt=0, le=5, description="Distance l between the wheels, m.")
    dt: float = Field(0.05, gt=0, le=0.5, description="Integration time step of the kinematics, s.")
    max_speed: float = Field(0.5, gt=0, le=5, description="Maximum linear speed, m/s.")
    max_turn_rate: float = Field(0.8, gt=0, le=10, description="Maximum rotation rate, rad/s.")
    heading_gain: float = Field(
        2.0, gt=0, le=100, description="Proportional gain from heading error to rotation rate, 1/s."
    )
    turn_in_place_angle: float = Field(
        math.radians(20.0), gt=0, le=math.pi,
        description="Heading error above which the robot stops and rotates in place, rad.",
    )
    waypoint_tolerance: float = Field(
        0.15, gt=0, le=2, description="Distance at which a waypoint counts as reached, m."
    )
    # Log stepping.
    step_distance: float = Field(
        0.25, gt=0, description="Emit a log step after this much travel since the last one, m."
    )
    step_angle: float = Field(
        math.radians(10.0), gt=0,
        description="Emit a log step after this much rotation since the last one, rad.",
    )
    # Odometry error model.
    wheel_scale_error_left: float = Field(
        0.010, ge=-0.2, le=0.2,
        description="Systematic scale error of the left wheel: measured = true (1 + e), unitless.",
    )
    wheel_scale_error_right: float = Field(
        0.0105, ge=-0.2, le=0.2,
        description="Systematic scale error of the right wheel: measured = true (1 + e), unitless.",
    )
    wheel_noise: float = Field(
        0.003, ge=0, le=1,
        description="Random wheel noise k: per-step std k sqrt(|d|) for travel d, sqrt(m).",
    )
    wheelbase_error: float = Field(
        0.025, ge=-0.2, le=0.2,
        description="Relative error of the wheelbase the odometry assumes, unitless.",
    )
    heading_bias: float = Field(
        -0.001, ge=-0.1, le=0.1,
        description="Extra odometry rotation per metre travelled (e.g. drift), rad/m.",
    )
    # Laser.
    num_beams: int = Field(181, ge=2, le=10000, description="Beams per scan.")
    field_of_view: float = Field(
        math.pi, gt=0, le=2 * math.pi,
        description="Angle from the first to the last beam, centred ahead, rad.",
    )
    max_range: float = Field(20.0, gt=0, description="Laser no-return value and maximum range, m.")
    range_noise: float = Field(0.01, ge=0, description="Std of the Gaussian laser range noise, m.")
    # Landmark sensor.
    landmark_max_range: float = Field(
        8.0, gt=0, description="Landmarks farther than this are not observed, m."
    )
    landmark_range_noise: float = Field(
        0.05, ge=0, description="Std of the landmark range noise, m."
    )
    landmark_bearing_noise: float = Field(
        math.radians(1.0), ge=0, description="Std of the landmark bearing noise, rad."
    )
