"""``slamkit bench rbpf``: time per scan and peak memory of the ``rbpf`` backend on a CARMEN log.

``slamkit bench rbpf -p log=aces -p particles=30 --format json`` prints ``ms_per_scan``,
``peak_rss_mb`` and the rest of :func:`bench_rbpf`'s figures.
"""

from __future__ import annotations

import logging
import time
from typing import Any

import numpy as np

from backends.rbpf.backend import RbpfBackend
from backends.rbpf.config import RbpfConfig
from backends.rbpf.gmapping_reference import run_gmapping
from toolkit.datasets import shared_carmen_log
from toolkit.memory import peak_rss_mb, reset_peak, rss_mb
from toolkit.registry import register_benchmark
from toolkit.types import Log

logger = logging.getLogger(__name__)


def load_log(name: str) -> Log:
    """The shared CARMEN log ``name`` (e.g. ``"intel"``), or :class:`DatasetNotFoundError`."""
    return shared_carmen_log(f"{name}-corrected.log.gz", "the rbpf benchmark")

@register_benchmark("rbpf", "the rbpf backend on a shared CARMEN log: ms per scan and peak "
                    "memory (params: log, particles, scans, optimiser, seed_search, max_range, "
                    "gmapping)")
def bench_rbpf(log: str = "intel", particles: int = 30, scans: int | None = None,
               optimiser: str = "firefly", seed: int = 0,
               seed_search: str = "none", max_range: float | None = None,
               gmapping: str | None = None) -> dict[str, Any]:
    """Run the filter once on (the first ``scans`` steps of) a shared CARMEN log.

    A 5-scan warm-up run compiles the numba kernels first, so neither time nor memory counts
    the JIT.

    Parameters
    ----------
    log : str
        ``intel``, ``aces``, ``freiburg-079``, ``fhw``, ``freiburg-101`` or ``edmonton``.
    particles : int
    scans : int, optional
        Only the first this many steps (default: all).
    optimiser : str
        ``none``, ``firefly``, ``gradient-descent`` or ``ant-colony``.
    seed : int
        Seed of the run's ``numpy.random.Generator``.
    seed_search : str
        ``none`` (the default), ``gated`` or ``correlative`` (``RbpfConfig.seed_search``).
    max_range : float, optional
        Usable beam range, m (default: ``RbpfConfig``'s, 20 m).
    gmapping : str, optional
        Path of a C++ gmapping binary speaking :mod:`backends.rbpf.gmapping_reference`'s
        protocol: it then runs on the same steps, with the same particle count and seed,
        right after the filter.

    Returns
    -------
    dict
        ``ms_per_scan`` (wall ms per log step), ``wall_s``, ``peak_rss_mb`` (process peak RSS
        while the filter ran, MiB, interpreter and log included), ``rss_before_mb``,
        ``scans``, ``particles``, ``log``, ``optimiser``, ``mean_n_eff``,
        ``distinct_tiles`` (log-odds tiles held), ``referenced_tiles`` (what unshared maps
        would hold), ``held_tile_mib`` and ``unshared_tile_mib`` (the same in MiB, log-odds and
        mean-hit tiles together). No ATE: backends may not import ``evaluation`` (score the
        estimate with ``evaluation.ate`` outside). With ``gmapping``, also
        ``gmapping_wall_s``, ``gmapping_ms_per_scan``, ``gmapping_peak_rss_mb`` (the
        binary's own report) and ``ratio_to_gmapping`` (``wall_s / gmapping_wall_s``).
    """
    data = load_log(log)
    if scans is not None:
        data = data.head(scans)
    ranged = {} if max_range is None else {"max_range": max_range}
    config = RbpfConfig(particles=particles, optimiser=optimiser, seed_search=seed_search,
                        **ranged)
    RbpfBackend(config).run(data.head(min(5, len(data))), np.random.default_rng(seed))
    before = rss_mb()
    reset_peak()
    started = time.perf_counter()
    estimate = RbpfBackend(config).run(data, np.random.default_rng(seed))
    wall = time.perf_counter() - started
    peak = peak_rss_mb()
    result = {"log": log, "scans": len(data), "particles": particles, "optimiser": optimiser,
              "seed_search": seed_search, "max_range": config.max_range,
              "ms_per_scan": 1000.0 * wall / len(data), "wall_s": wall, "peak_rss_mb": peak,
              "rss_before_mb": before, "mean_n_eff": estimate.diagnostics["mean_n_eff"],
              "distinct_tiles": estimate.diagnostics["distinct_tiles"],
              "referenced_tiles": estimate.diagnostics["referenced_tiles"],
              "held_tile_mib": estimate.diagnostics["held_tile_mib"],
              "unshared_tile_mib": estimate.diagnostics["unshared_tile_mib"]}
    logger.info("rbpf on %s: %.1f ms per scan, %.0f MiB peak", log, result["ms_per_scan"], peak)
    if gmapping is not None:
        report, _ = run_gmapping(gmapping, data, particles, seed)
        result.update(gmapping_wall_s=report["wall_s"],
                      gmapping_ms_per_scan=1000.0 * report["wall_s"] / len(data),
                      gmapping_peak_rss_mb=report["peak_rss_mib"],
                      ratio_to_gmapping=wall / report["wall_s"])
        logger.info("gmapping on %s: %.1f ms per scan; ratio %.2f", log,
                    result["gmapping_ms_per_scan"], result["ratio_to_gmapping"])
    return result
