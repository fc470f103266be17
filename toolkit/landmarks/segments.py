"""Line segments and corners from ordered 2D laser points.

The line-fitting half of :mod:`toolkit.landmarks.extract`: split-and-merge (Pavlidis & Horowitz
1974, "Segmentation of plane curves"), in the form Nguyen et al. compare ("A comparison of
line extraction algorithms using 2D laser rangefinder for indoor mobile robotics", IROS 2005),
with a total-least-squares fit of every segment, and the corner where two consecutive fitted
lines meet. Yao's hybrid grid/feature FastSLAM thesis (2011) keeps the "wall-like" part of a
scan as such segments (abstract; section 3.2.2.1, titled "Spilt [sic] and Combine Observations
into Segments").

Segments are inclusive index ranges ``(first, last)`` into one cluster's points; the point a
segment was split at belongs to both halves.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

_EPS = 1e-12


@dataclass(frozen=True, eq=False)
class Lines:
    """Total-least-squares lines of S segments.

    Attributes
    ----------
    centre : ndarray, shape (S, 2)
        Mean of each segment's points, metres.
    direction : ndarray, shape (S, 2)
        Unit direction, pointing from the first point towards the last.
    first, last : ndarray, shape (S, 2)
        The segment's first and last points projected onto its line, metres.
    count : ndarray of int, shape (S,)
        Number of points.
    """

    centre: np.ndarray
    direction: np.ndarray
    first: np.ndarray
    last: np.ndarray
    count: np.ndarray

    @property
    def length(self) -> np.ndarray:
        """Distance between the projected end points, shape (S,), metres."""
        return np.linalg.norm(self.last - self.first, axis=1)


def _farthest_from_chord(points: np.ndarray) -> tuple[int, float]:
    """Index and distance (m) of the point of ``points`` (n, 2) farthest from its end chord."""
    x0, y0 = points[0]
    cx, cy = points[-1, 0] - x0, points[-1, 1] - y0
    norm = math.hypot(cx, cy)
    if norm < _EPS:  # closed chain: distance from the shared end point
        dist, norm = np.hypot(points[:, 0] - x0, points[:, 1] - y0), 1.0
    else:
        dist = np.abs(cx * (points[:, 1] - y0) - cy * (points[:, 0] - x0))
    k = int(np.argmax(dist))
    return k, float(dist[k]) / norm


def split(points: np.ndarray, split_distance: float,
          min_points: int = 3) -> list[tuple[int, int]]:
    """Recursive split of an ordered point chain at the point farthest from the chord.

    Parameters
    ----------
    points : ndarray, shape (n, 2)
        One cluster's points in scan order, metres.
    split_distance : float
        A range is split while its farthest point lies more than this from the chord, metres.
    min_points : int
        Ranges of fewer points are not split further (their pieces would be dropped anyway).

    Returns
    -------
    list of (int, int)
        Inclusive index ranges in scan order; neighbours share their split point.
    """
    out: list[tuple[int, int]] = []
    stack = [(0, len(points) - 1)]
    while stack:
        i, j = stack.pop()
        if j - i + 1 >= max(3, min_points):
            k, dist = _farthest_from_chord(points[i:j + 1])
            if dist > split_distance:
                stack += [(i + k, j), (i, i + k)]  # the left half pops first: output stays ordered
                continue
        out.append((i, j))
    return out


def max_residual(points: np.ndarray) -> float:
    """Largest orthogonal distance (m) of ``points`` (n, 2) from their total-least-squares line."""
    rel = points - points.mean(axis=0)
    (sxx, sxy), (_, syy) = rel.T @ rel
    theta = 0.5 * math.atan2(2.0 * sxy, sxx - syy)
    return float(np.max(np.abs(rel[:, 1] * math.cos(theta) - rel[:, 0] * math.sin(theta))))


def merge(points: np.ndarray, ranges: list[tuple[int, int]],
          split_distance: float) -> list[tuple[int, int]]:
    """Merge neighbouring segments whose joint line fit stays within ``split_distance``.

    The merge step of split-and-merge (Nguyen et al. 2005): the chord test of
    :func:`split` over-splits noisy walls whose end points happen to be off the line.

    Parameters
    ----------
    points : ndarray, shape (n, 2)
        The cluster's points, metres.
    ranges : list of (int, int)
        Output of :func:`split`.
    split_distance : float
        Largest allowed orthogonal residual of the merged fit, metres.

    Returns
    -------
    list of (int, int)
    """
    out = [ranges[0]]
    for first, last in ranges[1:]:
        start = out[-1][0]
        if max_residual(points[start:last + 1]) <= split_distance:
            out[-1] = (start, last)
        else:
            out.append((first, last))
    return out


def fit_lines(points: np.ndarray, first: np.ndarray, last: np.ndarray) -> Lines:
    """Total-least-squares line of every segment at once, from cumulative moments.

    The direction is the principal axis of the segment's scatter matrix,
    ``theta = atan2(2 Sxy, Sxx - Syy) / 2``, which minimises the sum of squared orthogonal
    distances.

    Parameters
    ----------
    points : ndarray, shape (n, 2)
        Points of all segments, metres.
    first, last : ndarray of int, shape (S,)
        Inclusive index range of each segment into ``points``; ranges may overlap.

    Returns
    -------
    Lines
    """
    x, y = points[:, 0], points[:, 1]
    moments = np.column_stack([x, y, x * x, y * y, x * y])
    cumulative = np.vstack([np.zeros((1, 5)), np.cumsum(moments, axis=0)])
    count = last - first + 1
    mean = (cumulative[last + 1] - cumulative[first]) / count[:, None]
    sxx = mean[:, 2] - mean[:, 0] ** 2
    syy = mean[:, 3] - mean[:, 1] ** 2
    sxy = mean[:, 4] - mean[:, 0] * mean[:, 1]
    theta = 0.5 * np.arctan2(2.0 * sxy, sxx - syy)
    direction = np.column_stack([np.cos(theta), np.sin(theta)])
    centre = mean[:, :2]
    backward = np.einsum("ij,ij->i", points[last] - points[first], direction) < 0.0
    direction[backward] *= -1.0
    ends = [centre + np.einsum("ij,ij->i", points[idx] - centre, direction)[:, None] * direction
            for idx in (first, last)]
    return Lines(centre, direction, ends[0], ends[1], count)


def corners(lines: Lines, before: np.ndarray, after: np.ndarray, min_angle: float,
            max_gap: float) -> np.ndarray:
    """Corners where segment ``before[c]`` ends and segment ``after[c]`` begins.

    A pair gives a corner when the facing end points are within ``max_gap`` of each other,
    the lines differ in direction by at least ``min_angle``, and their intersection lies
    within ``max_gap`` of at least one of the two end points.

    Parameters
    ----------
    lines : Lines
    before, after : ndarray of int, shape (C,)
        Candidate pairs of consecutive segments of one cluster.
    min_angle : float
        Smallest angle between the two lines, radians, in ``[0, pi/2]``.
    max_gap : float
        Metres.

    Returns
    -------
    ndarray, shape (K, 2)
        Intersection points, metres, in the frame of the input points.
    """
    end, start = lines.last[before], lines.first[after]
    u, v = lines.direction[before], lines.direction[after]
    cross = u[:, 0] * v[:, 1] - u[:, 1] * v[:, 0]
    angle = np.arcsin(np.minimum(np.abs(cross), 1.0))
    ok = (np.linalg.norm(start - end, axis=1) <= max_gap) & (angle >= min_angle)
    delta = lines.centre[after] - lines.centre[before]
    with np.errstate(divide="ignore", invalid="ignore"):
        t = (delta[:, 0] * v[:, 1] - delta[:, 1] * v[:, 0]) / cross
    point = lines.centre[before] + t[:, None] * u
    near = np.minimum(np.linalg.norm(point - end, axis=1),
                      np.linalg.norm(point - start, axis=1)) <= max_gap
    return point[ok & near]
