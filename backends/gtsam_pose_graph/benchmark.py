"""``slamkit bench gtsam``: our pose-graph path against gtsam's own on w100 and w10000.

For each of gtsam's Manhattan-world graphs (``w100.graph``, ``w10000.graph``, TORO with
``EQUIV`` lines; Olson, Leonard & Teller, ICRA 2006):

* **ours**: :func:`toolkit.io.read_pose_graph` → :func:`~.optimizer.from_pose_graph` →
  :func:`~.optimizer.optimize` (which builds with :func:`~.optimizer.build_factor_graph`,
  untimed, then runs Levenberg–Marquardt);
* **gtsam's own**: ``gtsam.load2D`` → Levenberg–Marquardt on the graph it returns.

Both use the same :func:`~.optimizer.lm_params` (gtsam's defaults). Loading, building and
optimising are timed separately; the optimisation times are the median of ``repeats`` runs
of ``LevenbergMarquardtOptimizer(...)`` + ``optimize()`` only, the two paths interleaved in
the same process (alternating which goes first) so that both see the same machine load.
Ours is built without the prior on the first node (``from_pose_graph(..., prior=False)``),
so both optimise the same factors; with the prior, LM takes one iteration more on w10000.
"""

from __future__ import annotations

import logging
import time
from importlib.metadata import PackageNotFoundError, version
from typing import Any, Callable

import numpy as np

from backends.gtsam_pose_graph.optimizer import (
    build_factor_graph, from_pose_graph, lm_params, optimize,
)
from toolkit.config.experiment import GtsamDataset
from toolkit.datasets import gtsam_file
from toolkit.io import read_pose_graph
from toolkit.optional import require
from toolkit.registry import register_benchmark

logger = logging.getLogger(__name__)

GRAPHS = ("w100", "w10000")


def _version(package: str) -> str:
    try:
        return version(package)
    except PackageNotFoundError:
        return "unknown"


def _timed(func: Callable[[], Any]) -> tuple[float, Any]:
    start = time.perf_counter()
    out = func()
    return time.perf_counter() - start, out


def _gtsam_lm(gtsam: Any, graph: Any, values: Any) -> tuple[float, Any]:
    """Seconds and result of gtsam's own LM run (optimizer construction + optimize), timed
    exactly as :func:`~.optimizer.optimize` times ours."""
    params = lm_params()
    start = time.perf_counter()
    optimizer = gtsam.LevenbergMarquardtOptimizer(graph, values, params)
    result = optimizer.optimize()
    return time.perf_counter() - start, (result, optimizer.iterations())


def _bench_graph(gtsam: Any, name: str, repeats: int) -> dict[str, Any]:
    path = gtsam_file(GtsamDataset(name=name, file=f"{name}.graph"))
    load_s, pose_graph = _timed(lambda: read_pose_graph(path))
    gtsam_load_s, (gtsam_graph, gtsam_values) = _timed(lambda: gtsam.load2D(str(path)))
    problem = from_pose_graph(pose_graph, prior=False)  # the same factors as load2D's
    build_s, _ = _timed(lambda: build_factor_graph(problem))
    ours_s, theirs_s = [], []
    for r in range(repeats):
        for which in (("ours", "gtsam") if r % 2 == 0 else ("gtsam", "ours")):
            if which == "ours":
                ours = optimize(problem, method="lm")
                ours_s.append(ours.seconds)
            else:
                seconds, (theirs, theirs_iterations) = _gtsam_lm(gtsam, gtsam_graph,
                                                                 gtsam_values)
                theirs_s.append(seconds)
    out = {
        "initial_error": ours.initial_error, "final_error": ours.final_error,
        "gtsam_initial_error": gtsam_graph.error(gtsam_values),
        "gtsam_final_error": gtsam_graph.error(theirs),
        "iterations": ours.iterations, "gtsam_iterations": theirs_iterations,
        "optimize_s": float(np.median(ours_s)), "gtsam_optimize_s": float(np.median(theirs_s)),
        "load_s": load_s, "gtsam_load_s": gtsam_load_s, "build_s": build_s,
    }
    logger.debug("%s: %s", name, out)
    return {f"{name}_{key}": value if isinstance(value, int) else float(value)
            for key, value in out.items()}


@register_benchmark("gtsam", "Levenberg-Marquardt on gtsam's w100 and w10000 through slamkit's "
                    "graph path; time ratio to gtsam.load2D + LM in the same run")
def bench_gtsam(repeats: int = 3) -> dict[str, Any]:
    """Errors and timings of our LM path against gtsam's own on w100 and w10000.

    Parameters
    ----------
    repeats : int
        Optimisation runs per path and graph; the median is reported.

    Returns
    -------
    dict
        Per graph ``g`` in ``("w100", "w10000")``: ``g_initial_error``, ``g_final_error``
        (ours; gtsam's graph error, dimensionless), ``g_gtsam_initial_error``,
        ``g_gtsam_final_error``, ``g_optimize_s`` and ``g_gtsam_optimize_s`` (median
        optimisation wall time, s), ``g_iterations`` and ``g_gtsam_iterations`` (LM),
        ``g_load_s`` (our reader) and ``g_gtsam_load_s``
        (``gtsam.load2D``), ``g_build_s`` (arrays → gtsam graph and values); plus
        ``time_ratio_to_gtsam`` (ours / gtsam's optimisation time on w10000), ``repeats``
        and ``gtsam_version``.
    """
    if repeats < 1:
        raise ValueError("repeats must be at least 1")
    gtsam = require("gtsam")
    out: dict[str, Any] = {}
    for name in GRAPHS:
        out.update(_bench_graph(gtsam, name, repeats))
    out["time_ratio_to_gtsam"] = out["w10000_optimize_s"] / out["w10000_gtsam_optimize_s"]
    out["repeats"] = repeats
    out["gtsam_version"] = _version("gtsam")
    return out
