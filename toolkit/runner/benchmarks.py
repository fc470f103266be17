"""Named benchmarks for ``slamkit bench NAME``; each is a library function returning a dict.

A benchmark prints absolute figures and, where a reference implementation runs here, the
ratio to it measured in the same run. Later issues add entries (fitness, scanmatch, gtsam).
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


BENCHMARKS: dict[str, Benchmark] = {
    "ate": Benchmark("ate", "ATE (SE(2)-aligned) of 100,000 poses; ratio to evo's APE", _bench_ate),
    "fitness": Benchmark("fitness", "Duckett fitness of 50 candidate trajectories, freiburg-079; "
                         "ratio to a plain numba Bresenham", _bench_fitness),
}


def get_benchmark(name: str) -> Benchmark:
    """The benchmark called ``name``; suggests the closest when unknown."""
    if name not in BENCHMARKS:
        close = difflib.get_close_matches(name, BENCHMARKS, n=1)
        hint = f"; did you mean {close[0]!r}?" if close else ""
        raise UnknownNameError(f"unknown benchmark {name!r}{hint} (available: {', '.join(BENCHMARKS)})")
    return BENCHMARKS[name]
