"""``slamkit bench scanmatch``: consecutive-scan matching on the intel log.

Scan ``k + 1`` (query) is matched against scan ``k`` (reference) with the logged odometry
increment as the guess, by :func:`match_scans` with the default config and again with
``icp="none"`` (the correlative search alone). Each match is timed end to end, the
likelihood grids included. The errors are against the increments of the log's corrected
poses (a SLAM result, not ground truth, but consistent with the scans to a few cm).
"""

from __future__ import annotations

import logging
import time
from typing import Any

import numpy as np

from toolkit import se2
from toolkit.datasets import shared_carmen_log
from toolkit.registry import register_benchmark
from toolkit.scanmatch.config import ScanMatchConfig
from toolkit.scanmatch.matcher import match_scans
from toolkit.scanmatch.result import MatchResult
from toolkit.types import Log

logger = logging.getLogger(__name__)

LOG_FILE = "intel-corrected.log.gz"


def load_benchmark_log() -> Log:
    """intel from the data path, or :class:`DatasetNotFoundError`."""
    return shared_carmen_log(LOG_FILE, "the scan-matching benchmark")

def scan_pairs(log: Log, n_pairs: int) -> list[tuple[np.ndarray, np.ndarray, np.ndarray]]:
    """``(reference points, query points, odometry guess)`` for scans ``k, k + 1``."""
    n = min(int(n_pairs), len(log) - 1)
    return [(log.scans.points(k), log.scans.points(k + 1), log.odometry[k]) for k in range(n)]


def _time_matches(pairs, config: ScanMatchConfig) -> tuple[float, list[MatchResult]]:
    """Seconds for matching every pair, and the results."""
    match_scans(*pairs[0], config)  # compile or load the kernels, untimed
    start = time.perf_counter()
    results = [match_scans(ref, query, guess, config) for ref, query, guess in pairs]
    return time.perf_counter() - start, results


def _errors(results: list[MatchResult], truth: np.ndarray) -> tuple[float, float]:
    """Median translation (m) and rotation (deg) error of the matched increments."""
    err = se2.between(truth, np.array([r.pose for r in results]))
    return (float(np.median(np.hypot(err[:, 0], err[:, 1]))),
            float(np.degrees(np.median(np.abs(err[:, 2])))))


@register_benchmark("scanmatch", "correlative + ICP matches per second, consecutive intel "
                    "scans with the odometry as guess")
def bench_scanmatch(n_pairs: int = 300) -> dict[str, Any]:
    """Time consecutive-scan matching on intel.

    Parameters
    ----------
    n_pairs : int
        Scan pairs ``(k, k + 1)``, ``k = 0 .. n_pairs - 1``.

    Returns
    -------
    dict
        ``matches_per_s``, ``ms_per_match``, ``median_score``, ``fraction_ok``,
        ``icp_kept_fraction`` and the median errors ``median_error_m`` /
        ``median_error_deg`` for the default config; ``correlative_matches_per_s``,
        ``correlative_ms_per_match``, ``correlative_median_error_m`` / ``_deg`` for
        ``icp="none"``; ``odometry_median_error_m`` / ``_deg`` of the guesses; ``pairs``,
        ``points_per_scan``, ``log``. The kernels are single-threaded.
    """
    log = load_benchmark_log()
    pairs = scan_pairs(log, n_pairs)
    truth = log.reference.increments()[: len(pairs)]
    full_s, full = _time_matches(pairs, ScanMatchConfig())
    corr_s, corr = _time_matches(pairs, ScanMatchConfig(icp="none"))
    err_m, err_deg = _errors(full, truth)
    corr_m, corr_deg = _errors(corr, truth)
    odo_m, odo_deg = _errors([MatchResult(g, np.eye(3), 0.0, True) for *_, g in pairs], truth)
    logger.debug("%d matches: %.1f ms each, correlative only %.1f ms", len(pairs),
                 1e3 * full_s / len(pairs), 1e3 * corr_s / len(pairs))
    return {
        "matches_per_s": len(pairs) / full_s,
        "pairs": len(pairs),
        "ms_per_match": 1e3 * full_s / len(pairs),
        "median_score": float(np.median([r.score for r in full])),
        "fraction_ok": float(np.mean([r.ok for r in full])),
        "icp_kept_fraction": float(np.mean([r.iterations > 0 for r in full])),
        "median_error_m": err_m,
        "median_error_deg": err_deg,
        "correlative_matches_per_s": len(pairs) / corr_s,
        "correlative_ms_per_match": 1e3 * corr_s / len(pairs),
        "correlative_median_error_m": corr_m,
        "correlative_median_error_deg": corr_deg,
        "odometry_median_error_m": odo_m,
        "odometry_median_error_deg": odo_deg,
        "points_per_scan": float(np.mean([len(q) for _, q, _ in pairs])),
        "log": LOG_FILE,
    }
