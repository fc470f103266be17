"""Where a landmark backend's observations come from: the log's own, or extracted from its scans."""

from __future__ import annotations

from dataclasses import dataclass
from typing import Literal

import numpy as np

from toolkit.errors import ConfigError
from toolkit.types import LandmarkObservations, Log

#: ``auto``: the log's landmark observations if it has any, else features of its scans.
LandmarkSource = Literal["auto", "log", "scans"]


def landmark_observations(log: Log, source: LandmarkSource, extractor=None) -> LandmarkObservations:
    """The observations a landmark backend runs on.

    Parameters
    ----------
    log : Log
    source : {"auto", "log", "scans"}
        ``log``: ``log.landmarks`` (simulator, Victoria Park; ids known). ``scans``: point
        features of the laser scans (:func:`toolkit.landmarks.extract.extract_landmarks`; ids
        unknown). ``auto``: ``log`` where the log has landmarks, else ``scans``.
    extractor : ExtractorConfig, optional
        Thresholds of the feature extractor.

    Raises
    ------
    ConfigError
        Naming the ``landmark_source`` field when the log lacks what it asks for.
    """
    if source == "auto":
        source = "log" if log.landmarks is not None else "scans"
    if source == "log":
        if log.landmarks is None:
            raise ConfigError(f"landmark_source 'log': log {log.metadata.name!r} has no "
                              "landmark observations (use 'scans' or 'auto')")
        return log.landmarks
    if log.scans is None:
        raise ConfigError(f"landmark_source {source!r}: log {log.metadata.name!r} has neither "
                          "landmark observations nor laser scans")
    from toolkit.landmarks.extract import extract_landmarks

    return extract_landmarks(log.scans, extractor)


@dataclass(frozen=True)
class FieldOfView:
    """Where the landmark sensor sees, taken from the observations themselves.

    Attributes
    ----------
    max_range : float
        Metres.
    min_bearing, max_bearing : float
        Radians, robot frame.
    """

    max_range: float
    min_bearing: float
    max_bearing: float

    @classmethod
    def of(cls, observations: LandmarkObservations) -> "FieldOfView":
        """The range and bearing span of ``observations`` (nothing visible if there are none)."""
        if len(observations) == 0:
            return cls(0.0, 0.0, 0.0)
        return cls(float(observations.ranges.max()), float(observations.bearings.min()),
                   float(observations.bearings.max()))

    def contains(self, z: np.ndarray) -> np.ndarray:
        """Which predicted observations ``z`` (K, 2) (range, bearing) fall inside, shape (K,)."""
        return (z[:, 0] <= self.max_range) & (z[:, 1] >= self.min_bearing) & (
            z[:, 1] <= self.max_bearing)


def stored_odometry_covariance(log: Log) -> np.ndarray | None:
    """The log's own odometry covariance, ``metadata.extra["odometry_covariance"]`` (the
    Victoria Park reader's), shape (N - 1, 3, 3) ordered (x, y, theta); None if it has none.

    Raises
    ------
    ValueError
        If the stored array does not have that shape.
    """
    given = log.metadata.extra.get("odometry_covariance")
    if given is None:
        return None
    cov = np.asarray(given, dtype=float)
    expected = (len(log.odometry), 3, 3)
    if cov.shape != expected:
        raise ValueError(f"metadata.extra['odometry_covariance'] has shape {cov.shape}, "
                         f"expected {expected}")
    return cov


def odometry_covariances(log: Log, mode: Literal["auto", "log", "alphas"],
                         alphas: tuple[float, float, float, float],
                         scale: float = 1.0) -> np.ndarray:
    """Covariance of every odometry increment, shape (N - 1, 3, 3), ordered (x, y, theta).

    Parameters
    ----------
    log : Log
    mode : {"auto", "log", "alphas"}
        ``log``: ``log.metadata.extra["odometry_covariance"]`` (the Victoria Park reader's);
        ``alphas``: :func:`toolkit.landmarks.model.odometry_covariance`; ``auto``: the log's if
        it has one.
    alphas : tuple of 4 floats
    scale : float
        Multiplies every covariance.

    Raises
    ------
    ConfigError
        Naming the ``odometry_noise`` field when the log has no covariance for ``log``.
    ValueError
        If the log's stored covariance has the wrong shape.
    """
    from toolkit.landmarks.model import odometry_covariance

    stored = stored_odometry_covariance(log)
    if mode == "log" and stored is None:
        raise ConfigError(f"odometry_noise 'log': log {log.metadata.name!r} stores no odometry "
                          "covariance (use 'alphas' or 'auto')")
    if mode != "alphas" and stored is not None:
        return scale * stored
    modelled = np.array([odometry_covariance(u, alphas) for u in log.odometry])
    return scale * modelled.reshape(-1, 3, 3)
