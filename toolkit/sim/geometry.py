"""Building blocks for world blueprints: walls with doors and niches, poles, paths."""

from __future__ import annotations

from collections.abc import Iterable, Sequence
from dataclasses import dataclass, field

import numpy as np

#: Poles are kept at least this far from openings (doors, niches), metres.
OPENING_CLEARANCE = 1.2
#: Poles along a corridor are kept at least this far (along it) from its corners, metres.
CORNER_CLEARANCE = 1.5

#: An opening in a wall: (position, width, depth), metres. Depth 0 is a door (a gap); a
#: non-zero depth is a niche, recessed to the right of the wall's direction if positive.
Opening = tuple[float, float, float]


@dataclass(frozen=True, eq=False)
class Blueprint:
    """Noise-free geometry of a world.

    Attributes
    ----------
    segments : ndarray, shape (S, 4)
        Wall segments ``(x0, y0, x1, y1)``, metres.
    landmarks : ndarray, shape (L, 2)
        Pole centres, metres.
    waypoints : ndarray, shape (W, 2)
        Path, metres.
    """

    segments: np.ndarray
    landmarks: np.ndarray
    waypoints: np.ndarray


@dataclass
class BlueprintBuilder:
    """Collects walls, poles and a path; :meth:`build` freezes them into a :class:`Blueprint`."""

    segments: list[tuple[float, float, float, float]] = field(default_factory=list)
    openings: list[tuple[float, float]] = field(default_factory=list)
    landmarks: list[tuple[float, float]] = field(default_factory=list)
    waypoints: list[tuple[float, float]] = field(default_factory=list)

    def wall(self, p0: Sequence[float], p1: Sequence[float],
             openings: Iterable[Opening] = ()) -> None:
        """A straight wall from ``p0`` to ``p1`` (metres) with doors and niches.

        Parameters
        ----------
        p0, p1 : sequence of 2 floats
            End points, metres.
        openings : iterable of (s, width, depth)
            ``s`` is the opening's centre as the distance from ``p0``, metres.
        """
        a, b = np.asarray(p0, dtype=float), np.asarray(p1, dtype=float)
        u = (b - a) / np.linalg.norm(b - a)
        right = np.array([u[1], -u[0]])
        cursor = a
        for s, width, depth in sorted(openings):
            lo, hi = a + (s - width / 2) * u, a + (s + width / 2) * u
            self._segment(cursor, lo)
            if depth:
                lo_back, hi_back = lo + depth * right, hi + depth * right
                self._segment(lo, lo_back)
                self._segment(lo_back, hi_back)
                self._segment(hi_back, hi)
            self.openings.append(tuple(a + s * u))
            cursor = hi
        self._segment(cursor, b)

    def rect(self, x0: float, y0: float, x1: float, y1: float, *,
             south: Iterable[Opening] = (), east: Iterable[Opening] = (),
             north: Iterable[Opening] = (), west: Iterable[Opening] = ()) -> None:
        """An axis-aligned rectangle of walls; openings by absolute coordinate per side.

        Parameters
        ----------
        x0, y0, x1, y1 : float
            Lower-left and upper-right corners, metres.
        south, east, north, west : iterable of (coordinate, width, depth)
            Openings in each side, the centre given as the x (south, north) or y (east, west)
            coordinate. A positive depth recesses a niche outwards, a negative one inwards.
        """
        # Sides run counter-clockwise, so "right of the direction" is outwards.
        self.wall((x0, y0), (x1, y0), [(c - x0, w, d) for c, w, d in south])
        self.wall((x1, y0), (x1, y1), [(c - y0, w, d) for c, w, d in east])
        self.wall((x1, y1), (x0, y1), [(x1 - c, w, d) for c, w, d in north])
        self.wall((x0, y1), (x0, y0), [(y1 - c, w, d) for c, w, d in west])

    def poles(self, points: Iterable[Sequence[float]]) -> None:
        """Poles at explicit positions, metres."""
        self.landmarks.extend((float(x), float(y)) for x, y in points)

    def poles_along(self, polyline: np.ndarray, spacing: float, offset: float) -> None:
        """Poles every ``spacing`` metres along a corridor centre line, alternating sides.

        Poles near a corner of ``polyline`` or near an opening are left out.

        Parameters
        ----------
        polyline : ndarray, shape (P, 2)
            Corridor centre line, metres.
        spacing : float
            Distance between candidate poles along the line, metres.
        offset : float
            Lateral distance of the poles from the centre line, metres.
        """
        seg = np.diff(polyline, axis=0)
        length = np.linalg.norm(seg, axis=1)
        corners = np.concatenate([[0.0], np.cumsum(length)])
        s = np.arange(spacing / 2, corners[-1], spacing)
        i = np.searchsorted(corners, s, side="right") - 1
        u = seg[i] / length[i, None]
        side = np.where(np.arange(len(s)) % 2 == 0, 1.0, -1.0)
        normal = np.stack([-u[:, 1], u[:, 0]], axis=1) * (side * offset)[:, None]
        points = polyline[i] + u * (s - corners[i])[:, None] + normal
        near_corner = np.min(np.abs(s[:, None] - corners[None, :]), axis=1) < CORNER_CLEARANCE
        keep = ~near_corner & self._clear_of_openings(points)
        self.poles(points[keep])

    def path(self, waypoints: Iterable[Sequence[float]]) -> None:
        """Append waypoints to the path, metres."""
        self.waypoints.extend((float(x), float(y)) for x, y in waypoints)

    def build(self) -> Blueprint:
        """Freeze into a :class:`Blueprint`."""
        return Blueprint(
            segments=np.array(self.segments, dtype=float).reshape(-1, 4),
            landmarks=np.array(self.landmarks, dtype=float).reshape(-1, 2),
            waypoints=np.array(self.waypoints, dtype=float).reshape(-1, 2),
        )

    def _segment(self, p: np.ndarray, q: np.ndarray) -> None:
        if np.linalg.norm(q - p) > 1e-9:
            self.segments.append((float(p[0]), float(p[1]), float(q[0]), float(q[1])))

    def _clear_of_openings(self, points: np.ndarray) -> np.ndarray:
        if not self.openings:
            return np.ones(len(points), dtype=bool)
        gaps = np.asarray(self.openings)
        dist = np.linalg.norm(points[:, None, :] - gaps[None, :, :], axis=2)
        return dist.min(axis=1) >= OPENING_CLEARANCE
