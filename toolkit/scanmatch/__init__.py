"""The shared 2D scan matcher: Olson's correlative search, then ICP.

* :func:`match_scans` — relative pose of a query scan in a reference scan's (or submap's)
  frame, from a guess; :class:`ScanMatcher` reuses one reference for many queries.
* :class:`ScanMatchConfig` — the settings; :class:`MatchResult` — pose, covariance, score.
* The building blocks: :class:`LikelihoodGrid` (Olson's lookup table and its
  multi-resolution bound), :func:`correlative_match` (branch-and-bound search, Olson,
  "Real-time correlative scan matching", ICRA 2009) and :func:`icp_refine` (point-to-line
  ICP after Censi 2008 / Low 2004, or open3d).
* :func:`bench_scanmatch` — matches per second on consecutive intel scans.
"""

from toolkit.scanmatch.benchmark import bench_scanmatch
from toolkit.scanmatch.config import ScanMatchConfig
from toolkit.scanmatch.correlative import SearchWindow, correlative_match, search_window
from toolkit.scanmatch.icp import LineCloud, icp_refine
from toolkit.scanmatch.likelihood import LikelihoodGrid
from toolkit.scanmatch.matcher import ScanMatcher, match_scans
from toolkit.scanmatch.result import MatchResult

__all__ = [
    "LikelihoodGrid",
    "LineCloud",
    "MatchResult",
    "ScanMatchConfig",
    "ScanMatcher",
    "SearchWindow",
    "bench_scanmatch",
    "correlative_match",
    "icp_refine",
    "match_scans",
    "search_window",
]
