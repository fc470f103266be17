"""What a landmark backend reads from a log before its first step, checked against its config."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from toolkit.errors import ConfigError
from toolkit.landmarks.config import LandmarkFilterConfig
from toolkit.landmarks.source import FieldOfView, landmark_observations, odometry_covariances
from toolkit.types import LandmarkObservations, Log


@dataclass(frozen=True, eq=False)
class LandmarkInputs:
    """A landmark backend's inputs.

    Attributes
    ----------
    observations : LandmarkObservations
        The log's, or the scans' features (``landmark_source``).
    odometry_covariance : ndarray, shape (N - 1, 3, 3)
        Of every odometry increment, ordered (x, y, theta), scaled by ``odometry_noise_scale``.
    field_of_view : FieldOfView
        Where the landmark sensor sees (for negative evidence).
    """

    observations: LandmarkObservations
    odometry_covariance: np.ndarray
    field_of_view: FieldOfView


def landmark_inputs(log: Log, config: LandmarkFilterConfig, backend: str) -> LandmarkInputs:
    """Observations, odometry covariances and field of view of ``log`` for ``config``.

    Raises
    ------
    ConfigError
        Naming the ``association`` field when it is ``known`` and the observations carry no
        ids (features from scans), or the field that asks the log for what it lacks.
    """
    observations = landmark_observations(log, config.landmark_source, config.extractor)
    if config.association == "known" and np.any(observations.ids < 0):
        other = "'nearest' or 'jcbb'" if backend == "ekf" else "'nearest'"
        raise ConfigError(f"{backend}: association 'known': the observations of "
                          f"{log.metadata.name!r} carry no landmark ids (features from "
                          f"scans?); use {other}")
    covariance = odometry_covariances(log, config.odometry_noise, config.alphas,
                                      config.odometry_noise_scale)
    return LandmarkInputs(observations, covariance, FieldOfView.of(observations))
