"""Point landmarks from planar laser scans, so landmark backends run on CARMEN logs.

Yao's hybrid grid/feature FastSLAM thesis (2011; abstract, and section 3.2.1 "The Decision
Process" by its contents) sorts the points of a scan into "anchor-like" objects, filtered as
FastSLAM point landmarks, and "wall-like" structure, kept as line segments (section 3.2.2.1).
This module follows that split and turns both parts into range-bearing point landmarks:

1. beams at or beyond the maximum range are dropped;
2. the remaining points, in beam order, are cut into clusters wherever consecutive points are
   farther apart than ``max(break_distance, break_ratio * r)`` (``r`` the nearer range) or a
   beam between them is missing;
3. a small cluster standing in front of both its neighbouring beams is an anchor-like point
   landmark at its centroid, pushed back by the radius correction of
   ``ExtractorConfig.cluster_radius_correction`` unless that is off (kind :data:`CLUSTER`);
4. the other clusters are cut into lines by split-and-merge (Pavlidis & Horowitz 1974; Nguyen
   et al., IROS 2005), see :mod:`toolkit.landmarks.segments`;
5. two consecutive lines of one cluster that meet at a clear angle give a corner at the
   intersection of their fitted lines (kind :data:`CORNER`).

A full-circle scan (360 degrees) is treated as a ring: its last and first beams are neighbours.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from pydantic import BaseModel, ConfigDict, Field

from toolkit import se2
from toolkit.landmarks import segments
from toolkit.types import LandmarkObservations, Scans

#: Value of ``kinds`` for a corner between two wall segments.
CORNER = 0
#: Value of ``kinds`` for a small anchor-like cluster (post, table leg).
CLUSTER = 1


class ExtractorConfig(BaseModel):
    """Thresholds of :func:`extract_scan`; the defaults suit the indoor CARMEN logs (SICK LMS)."""

    model_config = ConfigDict(extra="forbid", frozen=True)

    break_distance: float = Field(
        0.2, gt=0, description="Smallest gap between consecutive points that cuts a cluster, m."
    )
    break_ratio: float = Field(
        0.1, ge=0,
        description="The break gap grows as break_ratio * range of the nearer point, unitless.",
    )
    split_distance: float = Field(
        0.06, gt=0,
        description="Split-and-merge threshold: largest point distance from a segment's line, m.",
    )
    min_segment_points: int = Field(4, ge=2, description="Fewest points of a kept segment.")
    min_segment_length: float = Field(0.2, ge=0, description="Shortest kept segment, m.")
    corner_min_angle: float = Field(
        math.radians(35.0), gt=0, le=math.pi / 2,
        description="Smallest angle between two adjacent segments that makes a corner, rad.",
    )
    corner_max_gap: float = Field(
        0.3, gt=0,
        description="Largest distance between facing segment ends, and from the corner to "
        "the nearer of them, m.",
    )
    cluster_max_size: float = Field(
        0.4, gt=0,
        description="A cluster is anchor-like if its extent (largest point distance) is below "
        "this, m.",
    )
    cluster_min_points: int = Field(2, ge=1, description="Fewest points of an anchor cluster.")
    cluster_radius_correction: bool = Field(
        True,
        description="Push an anchor back along its bearing by (pi/4) * D / 2, the mean depth "
        "of beams spread evenly over the front of a round post of diameter D; D is the extent "
        "of its n points times n / (n - 1).",
    )
    max_range: float | None = Field(
        None, gt=0,
        description="Beams at or beyond this are ignored, m; None = the scan's max_range.",
    )
    range_sigma: float = Field(0.05, gt=0, description="Range std put into the covariance, m.")
    bearing_sigma: float = Field(
        math.radians(1.0), gt=0, description="Bearing std put into the covariance, rad."
    )
    corners: bool = Field(True, description="Extract corners between wall segments.")
    clusters: bool = Field(True, description="Extract small anchor-like clusters.")


@dataclass(frozen=True, eq=False)
class _Clusters:
    """The returned points of one scan in cluster order, and the clusters' index ranges."""

    beam: np.ndarray  # (M,) beam index of each point
    ranges: np.ndarray  # (M,) metres
    xy: np.ndarray  # (M, 2) robot frame, metres
    first: np.ndarray  # (C,) inclusive index ranges into the points
    last: np.ndarray  # (C,)


def _is_full_circle(angles: np.ndarray) -> bool:
    """Whether the beams cover 360 degrees, so the last beam neighbours the first."""
    if len(angles) < 3:
        return False
    step = float(np.median(np.diff(angles)))
    return bool(angles[-1] - angles[0] + 1.5 * step >= 2.0 * math.pi)


def _cluster(ranges: np.ndarray, angles: np.ndarray, limit: float, config: ExtractorConfig,
             circular: bool) -> _Clusters | None:
    """Cut the returned beams into clusters at range jumps and missing beams (steps 1-2)."""
    beam = np.flatnonzero((ranges < limit) & (ranges > 0.0))
    if len(beam) == 0:
        return None
    r, a = ranges[beam], angles[beam]
    xy = np.column_stack([r * np.cos(a), r * np.sin(a)])
    step = np.diff(beam, append=beam[0] + len(ranges))  # to the next point, around the ring
    dxy = np.diff(xy, axis=0, append=xy[:1])
    gap = np.hypot(dxy[:, 0], dxy[:, 1])
    near = np.minimum(r, np.append(r[1:], r[0]))
    cut = (step != 1) | (gap > np.maximum(config.break_distance, config.break_ratio * near))
    if circular and not cut[-1]:
        # Start the ring after a cut; a closed loop of wall starts at its nearest point.
        shift = int(np.argmax(cut)) + 1 if cut.any() else int(np.argmin(r))
        beam, r, xy, cut = (np.roll(v, -shift, axis=0) for v in (beam, r, xy, cut))
    cut[-1] = True
    first = np.concatenate([[0], np.flatnonzero(cut[:-1]) + 1])
    return _Clusters(beam, r, xy, first, np.flatnonzero(cut))


def _in_front(cl: _Clusters, ranges: np.ndarray, limit: float, circular: bool) -> np.ndarray:
    """Clusters nearer than the beams on both sides of them, shape (C,) bool.

    No-return beams count as far; a cluster at the edge of a partial scan does not qualify.
    """
    n = len(ranges)
    left, right = cl.beam[cl.first] - 1, cl.beam[cl.last] + 1
    if circular:
        left, right = left % n, right % n
    far = np.where((ranges < limit) & (ranges > 0.0), ranges, np.inf)
    inside = (left >= 0) & (right < n)
    left, right = np.clip(left, 0, n - 1), np.clip(right, 0, n - 1)
    return inside & (far[left] > cl.ranges[cl.first]) & (far[right] > cl.ranges[cl.last])


def _anchors(cl: _Clusters, ranges: np.ndarray, limit: float, config: ExtractorConfig,
             circular: bool) -> tuple[np.ndarray, np.ndarray]:
    """Anchor-like clusters (step 3).

    Returns
    -------
    is_anchor : ndarray of bool, shape (C,)
    centres : ndarray, shape (A, 2)
        Centroids (radius-corrected if configured), robot frame, metres.
    """
    count = cl.last - cl.first + 1
    chord = np.linalg.norm(cl.xy[cl.last] - cl.xy[cl.first], axis=1)
    small = (count >= config.cluster_min_points) & (chord < config.cluster_max_size)
    is_anchor = small & _in_front(cl, ranges, limit, circular)
    centres = []
    for c in np.flatnonzero(is_anchor):
        pts = cl.xy[cl.first[c]:cl.last[c] + 1]
        extent = math.sqrt(float(np.max(np.sum((pts[:, None] - pts[None]) ** 2, axis=-1))))
        if extent >= config.cluster_max_size:
            is_anchor[c] = False
            continue
        centre = pts.mean(axis=0)
        if config.cluster_radius_correction and len(pts) > 1:
            diameter = extent * len(pts) / (len(pts) - 1)
            centre = centre * (1.0 + 0.125 * math.pi * diameter / np.hypot(*centre))
        centres.append(centre)
    return is_anchor, np.reshape(centres, (-1, 2))


def _corners(cl: _Clusters, skip: np.ndarray, config: ExtractorConfig) -> np.ndarray:
    """Corners between consecutive wall segments of each cluster (steps 4-5), shape (K, 2)."""
    count = cl.last - cl.first + 1
    seg_first, seg_last, seg_cluster = [], [], []
    for c in np.flatnonzero(~skip & (count >= config.min_segment_points)):
        start = int(cl.first[c])
        pts = cl.xy[start:cl.last[c] + 1]
        pieces = segments.split(pts, config.split_distance, config.min_segment_points)
        pieces = segments.merge(pts, pieces, config.split_distance)
        seg_first += [start + i for i, _ in pieces]
        seg_last += [start + j for _, j in pieces]
        seg_cluster += [c] * len(pieces)
    if len(seg_first) < 2:
        return np.zeros((0, 2))
    lines = segments.fit_lines(cl.xy, np.array(seg_first), np.array(seg_last))
    kept = np.flatnonzero((lines.count >= config.min_segment_points)
                          & (lines.length >= config.min_segment_length))
    same = np.asarray(seg_cluster)[kept[:-1]] == np.asarray(seg_cluster)[kept[1:]]
    return segments.corners(lines, kept[:-1][same], kept[1:][same],
                            config.corner_min_angle, config.corner_max_gap)


def _extract(ranges: np.ndarray, angles: np.ndarray, limit: float, config: ExtractorConfig,
             circular: bool) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """:func:`extract_scan` on validated input; ``limit`` already includes the config's cap."""
    cl = _cluster(ranges, angles, limit, config, circular)
    if cl is None:
        return np.zeros(0), np.zeros(0), np.zeros(0, dtype=np.int64)
    skip = np.zeros(len(cl.first), dtype=bool)
    anchors = np.zeros((0, 2))
    if config.clusters:
        skip, anchors = _anchors(cl, ranges, limit, config, circular)
    corners = _corners(cl, skip, config) if config.corners else np.zeros((0, 2))
    points = np.vstack([corners, anchors])
    kinds = np.repeat(np.array([CORNER, CLUSTER], dtype=np.int64), [len(corners), len(anchors)])
    bearings = se2.wrap_angle(np.arctan2(points[:, 1], points[:, 0]))
    order = np.argsort(bearings, kind="stable")
    return np.hypot(points[:, 0], points[:, 1])[order], bearings[order], kinds[order]


def _limit(max_range: float, config: ExtractorConfig) -> float:
    """The range at and beyond which beams are ignored, metres."""
    if not max_range > 0:
        raise ValueError(f"max_range must be positive, got {max_range}")
    return float(max_range if config.max_range is None else min(max_range, config.max_range))


def _check_angles(angles: np.ndarray) -> np.ndarray:
    """The beam angles (B,) as floats; raises ``ValueError`` unless strictly increasing."""
    angles = np.asarray(angles, dtype=float)
    if angles.ndim != 1 or np.any(np.diff(angles) <= 0):
        raise ValueError("beam angles must be a 1-D array in strictly increasing order")
    return angles


def extract_scan(ranges: np.ndarray, angles: np.ndarray, max_range: float,
                 config: ExtractorConfig) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Point landmarks (corners and anchor-like clusters) of one laser scan.

    Parameters
    ----------
    ranges : ndarray, shape (B,)
        Beam ranges, metres; a value ``>= max_range`` (or NaN, or ``<= 0``) is no return.
    angles : ndarray, shape (B,)
        Beam angles in the robot frame, radians, strictly increasing. Beams covering 360
        degrees are treated as a ring.
    max_range : float
        The sensor's no-return value, metres (capped by ``config.max_range`` if set).
    config : ExtractorConfig

    Returns
    -------
    ranges : ndarray, shape (K,)
        Metres.
    bearings : ndarray, shape (K,)
        Radians in the robot frame, wrapped to ``[-pi, pi)``; the features are sorted by it.
    kinds : ndarray of int, shape (K,)
        :data:`CORNER` (0) or :data:`CLUSTER` (1).

    Raises
    ------
    ValueError
        If the shapes disagree, the angles are not increasing or ``max_range <= 0``.
    """
    angles = _check_angles(angles)
    ranges = np.asarray(ranges, dtype=float)
    if ranges.shape != angles.shape:
        raise ValueError(f"ranges shape {ranges.shape} does not match angles {angles.shape}")
    limit = _limit(max_range, config)
    return _extract(ranges, angles, limit, config, _is_full_circle(angles))


def extract_landmarks(scans: Scans, config: ExtractorConfig | None = None) -> LandmarkObservations:
    """Point landmarks of every scan of a log, as range-bearing observations.

    Parameters
    ----------
    scans : Scans
        ``ranges`` (N, B), metres; ``angles`` (B,), radians; ``max_range``, metres.
    config : ExtractorConfig, optional
        Defaults to ``ExtractorConfig()``.

    Returns
    -------
    LandmarkObservations
        Sorted by step (bearing within a step); ``ids`` are all ``-1`` (unassociated);
        ``covariance`` is ``diag(range_sigma**2, bearing_sigma**2)`` for every observation.
        The feature kind is not kept; call :func:`extract_scan` for it.
    """
    config = ExtractorConfig() if config is None else config
    angles = _check_angles(scans.angles)
    limit, circular = _limit(scans.max_range, config), _is_full_circle(angles)
    parts = [_extract(row, angles, limit, config, circular) for row in scans.ranges]
    counts = [len(p[0]) for p in parts]
    n = int(sum(counts))
    covariance = np.tile(np.diag([config.range_sigma**2, config.bearing_sigma**2]), (n, 1, 1))
    return LandmarkObservations(
        step=np.repeat(np.arange(len(parts)), counts),
        ranges=np.concatenate([p[0] for p in parts]) if parts else np.zeros(0),
        bearings=np.concatenate([p[1] for p in parts]) if parts else np.zeros(0),
        ids=np.full(n, -1, dtype=np.int64),
        covariance=covariance,
    )
