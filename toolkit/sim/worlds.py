"""Simulated worlds: wall segments, pole landmarks and a path of waypoints.

Each world is a noise-free blueprint; :func:`get_world` adds the small per-seed jitter of
landmark positions and waypoints. Walls never change with the seed, so maps of one world built
from different seeds are comparable.

Random streams come from :func:`seed_streams`: one ``SeedSequence(seed)`` spawns an independent
child per purpose (:data:`STREAMS`), so changing e.g. the laser noise leaves the path alone.
"""

from __future__ import annotations

import difflib
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from toolkit.errors import ConfigError, UnknownNameError
from toolkit.sim import geometry as geo

#: Purposes of the independent random streams, in spawn order (never reorder: it would change
#: every simulated log).
STREAMS = ("world", "path", "odometry", "laser", "landmarks")

#: Pole radius, metres.
LANDMARK_RADIUS = 0.1
#: Standard deviation of the per-seed landmark jitter, metres (clipped at 2 sigma).
LANDMARK_JITTER = 0.05
#: Standard deviation of the per-seed waypoint jitter, metres (clipped at 2 sigma).
WAYPOINT_JITTER = 0.05


@dataclass(frozen=True, eq=False)
class World:
    """The geometry of one simulated world for one seed.

    Attributes
    ----------
    name : str
    segments : ndarray, shape (S, 4)
        Wall segments ``(x0, y0, x1, y1)``, metres.
    landmarks : ndarray, shape (L, 2)
        Pole centres, metres; the index is the landmark id.
    waypoints : ndarray, shape (W, 2)
        Path the robot follows, metres; ``waypoints[0]`` is the start position.
    landmark_radius : float
        Pole radius, metres (the laser hits poles as circles).
    """

    name: str
    segments: np.ndarray
    landmarks: np.ndarray
    waypoints: np.ndarray
    landmark_radius: float = LANDMARK_RADIUS

    @property
    def start_pose(self) -> np.ndarray:
        """Start pose ``(x, y, theta)``, shape (3,): first waypoint, facing the second."""
        d = self.waypoints[1] - self.waypoints[0]
        return np.array([*self.waypoints[0], np.arctan2(d[1], d[0])])

    def path_length(self) -> float:
        """Length of the waypoint polyline, metres."""
        return float(np.linalg.norm(np.diff(self.waypoints, axis=0), axis=1).sum())


def seed_streams(seed: int) -> dict[str, np.random.Generator]:
    """Independent random generators for each purpose in :data:`STREAMS`.

    Parameters
    ----------
    seed : int
        Dataset seed, ``>= 0``.

    Returns
    -------
    dict of str to numpy.random.Generator
    """
    if isinstance(seed, bool) or not isinstance(seed, (int, np.integer)) or seed < 0:
        raise ConfigError(f"seed must be a non-negative integer, got {seed!r}")
    children = np.random.SeedSequence(int(seed)).spawn(len(STREAMS))
    return {purpose: np.random.default_rng(child) for purpose, child in zip(STREAMS, children)}


def _office_loop() -> geo.Blueprint:
    """Office floor: a 2 m corridor loop around four rooms, two more rooms south of it.

    The corridor centre line is the rectangle (0, 0)–(22, 12); the path runs the loop
    counter-clockwise, tours room A (south-west) and room TR (inner north-east), and revisits
    the start.
    """
    b = geo.BlueprintBuilder()
    # Corridor: outer wall with doors to the south rooms and window niches; inner block.
    b.rect(-1, -1, 23, 13, south=[(5, 1.0, 0), (17, 1.0, 0)], east=[(4, 1.2, 0.3)],
           north=[(17, 1.2, 0.3), (7, 1.2, 0.3)], west=[(6, 1.2, 0.3)])
    b.rect(1, 1, 21, 11, south=[(6, 1.0, 0), (16, 1.0, 0)], east=[(8.5, 1.0, 0)],
           north=[(6, 1.0, 0)])
    b.wall((11, 1), (11, 11))  # inner block split into rooms BL, BR, TL, TR
    b.wall((1, 6), (21, 6))
    # South rooms A (x < 10) and B, joined by a door at y = -4.
    b.wall((-1, -1), (-1, -7))
    b.wall((-1, -7), (23, -7))
    b.wall((23, -7), (23, -1))
    b.wall((10, -7), (10, -1), openings=[(3.0, 1.0, 0)])
    # Furniture: inside the path's tours of rooms A and TR, and in rooms B and BL.
    b.rect(4, -4.6, 6, -3.9)
    b.rect(16.3, 8.3, 18.2, 9.2)
    b.rect(18, -5.5, 20.5, -4.5)
    b.rect(4, 3, 6, 4)
    corridor = np.array([[0, 0], [22, 0], [22, 12], [0, 12], [0, 0]], dtype=float)
    b.poles_along(corridor, spacing=2.0, offset=0.55)
    b.poles([(0, -1.5), (9.5, -1.5), (9.5, -6.5), (0, -6.5), (6.6, -4.25),  # room A
             (11, -6.5), (22, -6.5), (22, -1.5),  # room B
             (13.5, 8.75), (20.4, 6.6), (12, 6.6), (20.4, 10.5),  # room TR
             (2, 4.5), (2, 10), (10, 10)])  # rooms BL, TL
    b.path([(3, 0), (5, 0), (5, -3), (7.5, -3), (7.5, -5.5), (2.5, -5.5), (2.5, -3), (5, -3),
            (5, 0), (22, 0), (22, 8.5), (19, 8.5), (19, 7.5), (15.5, 7.5), (15.5, 10),
            (19, 10), (19, 8.5), (22, 8.5), (22, 12), (0, 12), (0, 0), (6, 0)])
    return b.build()


def _long_corridor() -> geo.Blueprint:
    """A 2 m corridor around an 88 m x 10 m block: one large, repetitive loop.

    Regularly spaced niches make places look alike, so closing the ~200 m loop is hard.
    """
    b = geo.BlueprintBuilder()
    outer_long = [(x, 1.2, 0.6) for x in np.arange(6.0, 88.0, 11.0)]
    inner_long = [(x, 1.0, -0.5) for x in np.arange(11.5, 86.0, 11.0)]
    b.rect(-1, -1, 89, 11, south=outer_long, north=outer_long, east=[(5, 1.2, 0.6)],
           west=[(5, 1.2, 0.6)])
    b.rect(1, 1, 87, 9, south=inner_long, north=inner_long)
    corridor = np.array([[0, 0], [88, 0], [88, 10], [0, 10], [0, 0]], dtype=float)
    b.poles_along(corridor, spacing=3.5, offset=0.55)
    b.path([(2, 0), (88, 0), (88, 10), (0, 10), (0, 0), (10, 0)])
    return b.build()


_WORLDS: dict[str, Callable[[], geo.Blueprint]] = {
    "office-loop": _office_loop,
    "long-corridor": _long_corridor,
}


def list_worlds() -> list[str]:
    """Names of the built-in worlds, sorted."""
    return sorted(_WORLDS)


def _blueprint(name: str) -> geo.Blueprint:
    if name not in _WORLDS:
        close = difflib.get_close_matches(str(name), list_worlds(), n=1)
        hint = f"; did you mean {close[0]!r}?" if close else ""
        known = ", ".join(list_worlds())
        raise UnknownNameError(f"unknown world {name!r}{hint} (known worlds: {known})")
    return _WORLDS[name]()


def _jitter(rng: np.random.Generator, points: np.ndarray, sigma: float) -> np.ndarray:
    return points + np.clip(rng.normal(0.0, sigma, points.shape), -2 * sigma, 2 * sigma)


#: Every world is shifted by this (metres) so that no wall lies exactly on a grid-cell boundary
#: (multiples of 1, 5 or 10 cm). A wall on a boundary splits its hits between two cell rows,
#: and the beams to one row then pass through the other: Duckett's MC1 of the *true*
#: trajectory doubled (10,421 against 4,053 once shifted, office-loop seed 2, 10 cm cells) and
#: ranked it below the drifting odometry. Real buildings are not aligned to a map grid.
WORLD_OFFSET = np.array([0.0317, 0.0583])


def get_world(name: str, seed: int = 0) -> World:
    """The geometry of world ``name`` with the landmark and waypoint jitter of ``seed``.

    Parameters
    ----------
    name : str
        One of :func:`list_worlds`.
    seed : int
        Dataset seed; the walls are the same for every seed.

    Returns
    -------
    World

    Raises
    ------
    UnknownNameError
        If ``name`` is not a known world; the message suggests the closest name.
    """
    blueprint = _blueprint(name)
    streams = seed_streams(seed)
    return World(
        name=name,
        segments=blueprint.segments + np.tile(WORLD_OFFSET, 2),
        landmarks=_jitter(streams["world"], blueprint.landmarks, LANDMARK_JITTER) + WORLD_OFFSET,
        waypoints=_jitter(streams["path"], blueprint.waypoints, WAYPOINT_JITTER) + WORLD_OFFSET,
    )
