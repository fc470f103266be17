"""Scan matching for the pose graph: the match covariance, the choice between hypotheses,
and the free-space check of a loop.

The matcher itself is :class:`toolkit.scanmatch.ScanMatcher` (Olson, "Real-time correlative
scan matching", ICRA 2009, then point-to-line ICP). :class:`GraphMatcher` adds what a pose
graph needs around it: a covariance that is honest along a corridor
(:func:`score_covariance`), the information of an edge (:func:`match_information`), and the
log-posterior that picks between a match near the guess and a farther one
(:meth:`GraphMatcher.log_posterior`). :func:`free_space_violation` checks a loop against the
free space its old scans saw.
"""

from __future__ import annotations

import numpy as np

from toolkit import se2
from toolkit.grid import count_grid, prepare_beams
from toolkit.scanmatch import MatchResult, ScanMatchConfig, ScanMatcher
from toolkit.types import Scans

#: Headings of the covariance lattice (:func:`covariance_lattice`).
COVARIANCE_HEADINGS = 21
#: Lattice of the wide covariance (:meth:`GraphMatcher.wide_covariance`): steps across the
#: window in x and y, and in theta.
WIDE_STEPS_XY = 13
WIDE_STEPS_THETA = 9
#: Reference points farther than the query's reach plus this from the guess are dropped, m.
CROP_MARGIN = 1.0


def half_widths(config: ScanMatchConfig) -> np.ndarray:
    """A matcher's search half-widths as a pose offset ``(xy, xy, theta)`` (3,), m and rad."""
    return np.array([config.window_xy, config.window_xy, config.window_theta])


def crop(points: np.ndarray, centre: np.ndarray, reach: float) -> np.ndarray:
    """The points (M', 2) within ``reach`` metres of ``centre`` (2,) (or (3,): x, y used)."""
    keep = np.hypot(points[:, 0] - centre[0], points[:, 1] - centre[1]) <= reach
    return points[keep]


def covariance_lattice(extent_xy: float, step_xy: float, extent_theta: float,
                       n_theta: int) -> np.ndarray:
    """Pose offsets (P, 3) of a regular lattice: ``|dx|, |dy| <= extent_xy`` in steps of
    ``step_xy`` (m), ``n_theta`` headings over ``[-extent_theta, extent_theta]`` (rad)."""
    n_xy = int(round(extent_xy / step_xy))
    xy = np.arange(-n_xy, n_xy + 1) * step_xy
    theta = np.linspace(-extent_theta, extent_theta, n_theta)
    return np.stack(np.meshgrid(xy, xy, theta, indexing="ij"), axis=-1).reshape(-1, 3)


def score_covariance(scores: np.ndarray, offsets: np.ndarray, points: float) -> np.ndarray:
    """Covariance (3, 3) of a match from its scores on a lattice of pose offsets.

    Olson's covariance (ICRA 2009, eqs. 14-16) weights every candidate by its likelihood;
    read as the product of M independent point likelihoods, a score ratio ``s / s_best``
    gives weight ``(s / s_best) ** M``, which for M of several hundred is far too sharp
    (neighbouring beams are not independent; along a corridor the pose is then as "certain"
    as across it). Here the exponent is an effective number of independent points,
    ``points``, calibrated on the shared logs (chi-square of the matched increments
    against the reference poses).

    Parameters
    ----------
    scores : ndarray, shape (P,)
        Mean likelihood at each offset (``LikelihoodGrid.score``), in ``[0, 1]``.
    offsets : ndarray, shape (P, 3)
        Pose offsets of the lattice (:func:`covariance_lattice`), m and rad.
    points : float
        Effective number of independent points, unitless.
    """
    log_s = np.log(np.maximum(scores, 1e-12))
    w = np.exp(points * (log_s - log_s.max()))
    mean = w @ offsets / w.sum()
    d = offsets - mean
    cov = (w[:, None] * d).T @ d / w.sum()
    return 0.5 * (cov + cov.T)


def match_information(covariance: np.ndarray, min_sigma_xy: float,
                      min_sigma_theta: float) -> np.ndarray:
    """Information (3, 3) of a matched edge: ``inv(cov + diag(floor^2))``.

    Parameters
    ----------
    covariance : ndarray, shape (3, 3)
        The match covariance, ordered ``(x, y, theta)``, m^2 and rad^2.
    min_sigma_xy, min_sigma_theta : float
        Floor added in quadrature, metres and radians.
    """
    floor = np.diag([min_sigma_xy**2, min_sigma_xy**2, min_sigma_theta**2])
    cov = np.asarray(covariance, dtype=float) + floor
    info = np.linalg.inv(0.5 * (cov + cov.T))
    return 0.5 * (info + info.T)


def diagonal_information(sigma_xy: float, sigma_theta: float) -> np.ndarray:
    """``diag(1/sigma_xy^2, 1/sigma_xy^2, 1/sigma_theta^2)``, shape (3, 3)."""
    return np.diag([sigma_xy**-2, sigma_xy**-2, sigma_theta**-2])


def free_space_violation(scans: Scans, poses: np.ndarray, query: np.ndarray, pose: np.ndarray,
                         resolution: float, range_cut: float, min_free: int = 2) -> float:
    """Fraction of the query's hits that land where the reference scans saw free space.

    The reference scans are ray-cast into a count grid (:func:`toolkit.grid.count_grid`: a
    beam marks every cell before its end empty). A query hit at ``pose`` violates free space
    if its cell was crossed by at least ``min_free`` beams and neither it nor any of its 8
    neighbours holds a reference hit. A wrong loop along parallel walls puts the query's wall
    on the reference's corridor: many violations, whatever its likelihood score.

    Parameters
    ----------
    scans : Scans
        The reference key scans, (S, B) ranges.
    poses : ndarray, shape (S, 3)
        Their poses in the reference frame.
    query : ndarray, shape (M, 2)
        Query hits in the query robot frame, metres.
    pose : ndarray, shape (3,)
        Candidate pose of the query in the reference frame.
    resolution : float
        Grid cell, metres.
    range_cut : float
        Reference beams are cut here (longer ones are free space up to it), metres.
    min_free : int
        Beams that must have crossed a cell for it to count as free.

    Returns
    -------
    float
        In ``[0, 1]``; 0 when no query hit falls in a known cell.
    """
    beams = prepare_beams(scans, beam_step=1, range_cut=range_cut)
    grid = count_grid(poses, beams, resolution)
    occupied = grid.occupied > 0
    near_hit = occupied.copy()
    near_hit[1:] |= occupied[:-1]
    near_hit[:-1] |= occupied[1:]
    near_hit[:, 1:] |= near_hit[:, :-1].copy()
    near_hit[:, :-1] |= near_hit[:, 1:].copy()
    rows, cols = grid.spec.cell_of(se2.transform_points(pose, query))
    height, width = grid.spec.shape
    inside = (rows >= 0) & (rows < height) & (cols >= 0) & (cols < width)
    rows, cols = rows[inside], cols[inside]
    known = near_hit[rows, cols] | (grid.empty[rows, cols] >= min_free)
    if not known.any():
        return 0.0
    violating = ~near_hit[rows, cols] & (grid.empty[rows, cols] >= min_free)
    return float(violating.sum() / known.sum())


class GraphMatcher:
    """:class:`ScanMatcher` with the covariance of :func:`score_covariance`.

    Parameters
    ----------
    extent_xy : float
        Half-width of the covariance lattice in x and y, m; its step is ``resolution``.
    resolution : float
        Step of the lattice in x and y, m (the fine matcher's cell).
    extent_theta : float
        Half-width of the lattice in theta, rad (:data:`COVARIANCE_HEADINGS` headings).
    points : float
        Effective number of independent points (:func:`score_covariance`).
    """

    def __init__(self, extent_xy: float, resolution: float, extent_theta: float, points: float):
        self.lattice = covariance_lattice(extent_xy, resolution, extent_theta,
                                          COVARIANCE_HEADINGS)
        self.points = float(points)

    @staticmethod
    def search(reference: np.ndarray, query: np.ndarray, guess: np.ndarray,
               config: ScanMatchConfig) -> tuple[MatchResult, ScanMatcher]:
        """:meth:`ScanMatcher.match` of ``query`` (M, 2) on the ``reference`` (N, 2) points
        within its reach of ``guess`` (3,); the match and the matcher."""
        reach = config.max_range + config.window_xy + config.icp_max_distance + CROP_MARGIN
        matcher = ScanMatcher(crop(reference, guess, reach), config)
        return matcher.match(query, guess), matcher

    def match(self, reference: np.ndarray, query: np.ndarray, guess: np.ndarray,
              config: ScanMatchConfig) -> tuple[MatchResult, np.ndarray]:
        """:meth:`search`, and the covariance (3, 3) of :func:`score_covariance` on the
        matcher's fine likelihood grid round the match (the matcher's own where it failed)."""
        match, matcher = self.search(reference, query, guess, config)
        if not match.ok:
            return match, match.covariance
        near = query[np.hypot(query[:, 0], query[:, 1]) <= config.max_range]
        scores = matcher.grid_fine.score(match.pose + self.lattice, near)
        return match, score_covariance(scores, self.lattice, self.points)

    def wide_covariance(self, matcher: ScanMatcher, query: np.ndarray, pose: np.ndarray,
                        window: np.ndarray) -> np.ndarray:
        """Covariance (3, 3) of :func:`score_covariance` on a lattice spanning the whole
        search window ``(xy, theta)`` round ``pose``, scored on ``matcher``'s grid.

        Along a featureless corridor the score is flat over metres, beyond the fine lattice of
        :meth:`match`; this one sees it, so that such a loop constrains the graph across the
        corridor and not along it.
        """
        xy = np.linspace(-window[0], window[0], WIDE_STEPS_XY)
        theta = np.linspace(-window[1], window[1], WIDE_STEPS_THETA)
        offsets = np.stack(np.meshgrid(xy, xy, theta, indexing="ij"), axis=-1).reshape(-1, 3)
        near = query[np.hypot(query[:, 0], query[:, 1]) <= matcher.config.max_range]
        scores = matcher.grid_fine.score(pose + offsets, near)
        return score_covariance(scores, offsets, self.points)

    def log_posterior(self, match: MatchResult, guess: np.ndarray, spread: np.ndarray) -> float:
        """``points * log(score) - |offset / spread|^2 / 2``: the match's likelihood (read as
        in :func:`score_covariance`) times a Gaussian prior of standard deviation ``spread``
        (3,) round ``guess`` (Olson 2009 weighs the candidates by the motion prior too);
        ``-inf`` for a failed match."""
        if not match.ok or match.score <= 0.0:
            return -np.inf
        offset = se2.between(guess, match.pose) / spread
        return float(self.points * np.log(match.score) - 0.5 * offset @ offset)
