"""The scan matcher: correlative search, then ICP (:class:`ScanMatcher`, :func:`match_scans`)."""

from __future__ import annotations

import numpy as np

from toolkit import se2
from toolkit.scanmatch.config import ScanMatchConfig
from toolkit.scanmatch.correlative import correlative_match
from toolkit.scanmatch.icp import NORMAL_RADIUS, LineCloud, refine
from toolkit.scanmatch.likelihood import KERNEL_SIGMAS, LikelihoodGrid
from toolkit.scanmatch.result import MatchResult, failed, usable_hits

#: ICP's pose is kept unless its fine score falls more than this fraction below the
#: correlative score. The lattice maximum of a cell-quantised field is biased upwards: on
#: simulated pairs the true pose itself scores up to 10 % below it (half the time below at
#: all), while ICP is five times more accurate; a pose off the basin scores far lower.
ICP_SCORE_TOLERANCE = 0.1


class ScanMatcher:
    """Match many query scans against one reference (a scan or a submap).

    The likelihood grids are built once, the ICP's KD-tree and normals on first use.

    Parameters
    ----------
    reference : ndarray, shape (N, 2)
        Reference points in the reference frame, metres (one scan, or several scans already
        transformed into that frame). Used as given: no range cut.
    config : ScanMatchConfig
    """

    def __init__(self, reference: np.ndarray, config: ScanMatchConfig = ScanMatchConfig()):
        self.config = config
        self.reference = usable_hits(reference)
        self.grid_fine: LikelihoodGrid | None = None
        self.grid_coarse: LikelihoodGrid | None = None
        if len(self.reference) >= config.min_points:
            self.grid_fine = LikelihoodGrid.from_points(self.reference, config.resolution,
                                                        config.sigma)
            self.grid_coarse = self.grid_fine.coarsened(config.coarse_factor)
        self._lines: LineCloud | None = None

    @property
    def lines(self) -> LineCloud:
        """The reference prepared for point-to-line ICP (built on first use)."""
        if self._lines is None:
            self._lines = LineCloud.from_points(self.reference)
        return self._lines

    def match(self, query: np.ndarray, guess: np.ndarray) -> MatchResult:
        """Relative pose of a query scan: Olson's correlative search around ``guess``, then
        ICP per ``config.icp``, kept only if it stays inside the search window and its
        fine-grid score is not more than :data:`ICP_SCORE_TOLERANCE` (relative) below the
        correlative one.

        Parameters
        ----------
        query : ndarray, shape (M, 2)
            Hit points in the query robot frame, metres.
        guess : ndarray, shape (3,)
            Initial relative pose (e.g. the odometry increment), metres and radians.

        Returns
        -------
        MatchResult
            Covariance from the correlative search; ``iterations`` from ICP when its pose
            was kept.
        """
        guess = np.asarray(guess, dtype=float).reshape(3)
        if self.grid_fine is None:
            return failed(guess, self.config)
        coarse = correlative_match(self.grid_fine, self.grid_coarse, query, guess, self.config)
        if not coarse.ok or self.config.icp == "none":
            return coarse
        refined = refine(self.lines, query, coarse.pose, self.config)
        if not refined.ok:
            return coarse
        q = usable_hits(query, self.config.max_range)
        score = float(self.grid_fine.score(refined.pose, q)[0])
        if (score < (1.0 - ICP_SCORE_TOLERANCE) * coarse.score
                or not in_window(refined.pose, guess, self.config)):
            return coarse
        return MatchResult(refined.pose, coarse.covariance, score, True, refined.iterations)


def in_window(pose: np.ndarray, guess: np.ndarray, config: ScanMatchConfig) -> bool:
    """Whether ``pose`` (3,) lies in the correlative search window around ``guess`` (3,)."""
    step = config.resolution  # the lattice reaches up to one step past window_xy
    offset = np.abs(pose - guess)
    offset[2] = abs(float(se2.wrap_angle(pose[2] - guess[2])))
    return bool(offset[0] <= config.window_xy + step and offset[1] <= config.window_xy + step
                and offset[2] <= config.window_theta + 1e-9)


def match_scans(reference: np.ndarray, query: np.ndarray, guess: np.ndarray,
                config: ScanMatchConfig = ScanMatchConfig()) -> MatchResult:
    """Relative pose of ``query`` in the frame of ``reference`` (one-off :class:`ScanMatcher`).

    Reference points that no query point could reach (farther than ``max_range`` plus the
    search window and the ICP and likelihood reach from the guess) are dropped first.

    Parameters
    ----------
    reference : ndarray, shape (N, 2)
        Points in the reference frame, metres: one scan, or a submap of several scans
        already transformed into that frame.
    query : ndarray, shape (M, 2)
        Hit points in the query robot frame, metres.
    guess : ndarray, shape (3,)
        Initial relative pose ``(x, y, theta)`` (e.g. from wheel odometry).
    config : ScanMatchConfig

    Returns
    -------
    MatchResult
    """
    guess = np.asarray(guess, dtype=float).reshape(3)
    ref = usable_hits(reference)
    reach = (config.max_range + config.window_xy + config.icp_max_distance + NORMAL_RADIUS
             + KERNEL_SIGMAS * config.sigma + 2 * config.resolution)
    near = np.hypot(*(ref - guess[:2]).T) <= reach
    return ScanMatcher(ref[near], config).match(query, guess)

