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

from toolkit.errors import ConfigError, UnknownNameError


@dataclass(frozen=True)
class Benchmark:
    """A named benchmark: what it measures and the function that measures it."""

    name: str
    description: str
    run: Callable[..., dict[str, Any]]


#: Modules below the runner whose import registers their benchmarks (backends register theirs
#: when the registry loads the ``slamkit.backends`` entry points).
CORE_BENCHMARK_MODULES = ("evaluation.benchmark", "toolkit.grid.benchmark",
                          "toolkit.scanmatch.benchmark")


def all_benchmarks() -> dict[str, Benchmark]:
    """Every benchmark registered with :func:`toolkit.registry.register_benchmark`: the core's,
    evaluation's and the backends'."""
    import importlib

    from toolkit.registry import available_benchmarks

    for module in CORE_BENCHMARK_MODULES:
        importlib.import_module(module)
    return {name: Benchmark(name, desc, fn) for name, (desc, fn) in available_benchmarks().items()}


def parse_params(benchmark: Benchmark, params: list[str]) -> dict[str, Any]:
    """``NAME=VALUE`` strings as keyword arguments of ``benchmark.run`` (values read as YAML).

    Raises
    ------
    ConfigError
        A malformed item, or a name the benchmark's function does not take.
    """
    import inspect

    import yaml

    accepted = list(inspect.signature(benchmark.run).parameters)
    out: dict[str, Any] = {}
    for item in params:
        key, sep, value = item.partition("=")
        if not sep or not key:
            raise ConfigError(f"benchmark {benchmark.name!r}: parameter {item!r} is not NAME=VALUE")
        if key not in accepted:
            close = difflib.get_close_matches(key, accepted, n=1)
            hint = f"; did you mean {close[0]!r}?" if close else ""
            raise ConfigError(f"benchmark {benchmark.name!r} takes no parameter {key!r}{hint} "
                              f"(it takes: {', '.join(accepted) or 'none'})")
        out[key] = yaml.safe_load(value)
    return out


def get_benchmark(name: str) -> Benchmark:
    """The benchmark called ``name``; suggests the closest when unknown."""
    benchmarks = all_benchmarks()
    if name not in benchmarks:
        close = difflib.get_close_matches(name, benchmarks, n=1)
        hint = f"; did you mean {close[0]!r}?" if close else ""
        raise UnknownNameError(
            f"unknown benchmark {name!r}{hint} (available: {', '.join(sorted(benchmarks))})")
    return benchmarks[name]
