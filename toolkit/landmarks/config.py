"""Settings every landmark backend shares (EKF-SLAM, FastSLAM): where the observations come
from, how they are associated, and the odometry noise (Probabilistic Robotics, Table 5.6)."""

from __future__ import annotations

from typing import Literal

from pydantic import Field

from toolkit.backend import BackendConfig
from toolkit.landmarks.extract import ExtractorConfig
from toolkit.landmarks.source import LandmarkSource


class LandmarkFilterConfig(BackendConfig):
    """Fields the EKF and FastSLAM share: where observations come from, motion noise."""

    landmark_source: LandmarkSource = Field(
        "auto", description="'log': the log's landmark observations (simulator, Victoria Park); "
        "'scans': point features extracted from the laser scans (extractor); 'auto': the log's "
        "where it has them, else the scans'.")
    extractor: ExtractorConfig = Field(
        default_factory=ExtractorConfig, description="Feature extractor thresholds (scans only).")
    association: Literal["known", "nearest", "jcbb"] = Field(
        "nearest", description="'known': the observations' landmark ids (simulator, Victoria "
        "Park); 'nearest': χ²-gated nearest neighbour; 'jcbb': joint compatibility branch and "
        "bound (EKF only).")
    gate_probability: float = Field(
        0.99, gt=0, lt=1, description="An observation pairs with a landmark only inside the χ² "
        "gate of this probability (2 dof: 9.21).")
    odometry_noise: Literal["auto", "log", "alphas"] = Field(
        "auto", description="'log': the log's per-step odometry covariance (Victoria Park); "
        "'alphas': the rotation-translation-rotation model with alpha1..4; 'auto': the log's "
        "where it has one.")
    # A tenth of the rbpf's (gmapping-like) values: with those the simulated odometry error was
    # 10-40x smaller than modelled and the EKF 0.45 m against 0.13 (office-loop, known ids).
    measurement_noise_scale: float = Field(
        1.0, gt=0, description="Multiplies every observation covariance (the log's or the "
        "extractor's); < 1 tightens a conservative one.")
    odometry_noise_scale: float = Field(
        1.0, gt=0, description="Multiplies every odometry covariance (the log's or the alphas'); "
        "> 1 inflates an over-confident one.")
    alpha1: float = Field(0.005, ge=0, description="Rotation noise from rotation, rad²/rad².")
    alpha2: float = Field(0.001, ge=0, description="Rotation noise from translation, rad²/m².")
    alpha3: float = Field(0.002, ge=0, description="Translation noise from translation, m²/m².")
    alpha4: float = Field(0.0005, ge=0, description="Translation noise from rotation, m²/rad².")

    @property
    def alphas(self) -> tuple[float, float, float, float]:
        return (self.alpha1, self.alpha2, self.alpha3, self.alpha4)
