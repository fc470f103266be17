"""Named benchmarks for ``slamkit bench NAME``; each is a library function returning a dict.

A benchmark prints absolute figures and, where a reference implementation runs here, the
ratio to it measured in the same run. Backends add theirs with
:func:`toolkit.registry.register_benchmark`.
"""

from __future__ import annotations

import difflib
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

from toolkit.errors import UnknownNameError


@dataclass(frozen=True)
class Benchmark:
    """A named benchmark: what it measures and the function that measures it."""

    name: str
    description: str
    run: Callable[[], dict[str, Any]]


def _bench_ate() -> dict[str, Any]:
    from evaluation.benchmark import bench_ate

    return bench_ate()


def _bench_fitness() -> dict[str, Any]:
    from toolkit.grid.benchmark import bench_fitness

    return bench_fitness()


def _bench_scanmatch() -> dict[str, Any]:
    from toolkit.scanmatch import bench_scanmatch

    return bench_scanmatch()


BENCHMARKS: dict[str, Benchmark] = {
    "ate": Benchmark("ate", "ATE (SE(2)-aligned) of 100,000 poses; ratio to evo's APE", _bench_ate),
    "fitness": Benchmark("fitness", "Duckett fitness of 50 candidate trajectories, freiburg-079; "
                         "ratio to a plain numba Bresenham", _bench_fitness),
    "scanmatch": Benchmark("scanmatch", "correlative + ICP matches per second, consecutive intel "
                           "scans with the odometry as guess", _bench_scanmatch),
}


def all_benchmarks() -> dict[str, Benchmark]:
    """The core's and evaluation's benchmarks, and those backends register
    (:func:`toolkit.registry.register_benchmark`)."""
    from toolkit.registry import available_benchmarks

    found = {name: Benchmark(name, desc, fn) for name, (desc, fn) in available_benchmarks().items()}
    return {**found, **BENCHMARKS}


def get_benchmark(name: str) -> Benchmark:
    """The benchmark called ``name``; suggests the closest when unknown."""
    benchmarks = all_benchmarks()
    if name not in benchmarks:
        close = difflib.get_close_matches(name, benchmarks, n=1)
        hint = f"; did you mean {close[0]!r}?" if close else ""
        raise UnknownNameError(
            f"unknown benchmark {name!r}{hint} (available: {', '.join(sorted(benchmarks))})")
    return benchmarks[name]
