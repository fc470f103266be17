"""The backend registry: filled by :func:`register_backend` and the ``slamkit.backends`` entry points.

Built-in backends live in the :mod:`backends` package, which is itself announced through the
entry-point group, so the core never imports it: ``toolkit`` stays below ``backends``.
An external package adds a backend by declaring, in its ``pyproject.toml``::

    [project.entry-points."slamkit.backends"]
    my-method = "my_package.my_module"        # a module whose import registers backends
    # or:  my-method = "my_package.my_module:MyBackend"  (a Backend subclass)
"""

from __future__ import annotations

import difflib
import logging
from collections.abc import Callable, Iterable
from typing import Any
from importlib.metadata import entry_points

from toolkit.backend import NEEDS, Backend, BackendConfig
from toolkit.errors import UnknownNameError

log = logging.getLogger(__name__)

ENTRY_POINT_GROUP = "slamkit.backends"

_REGISTRY: dict[str, type[Backend]] = {}
_BENCHMARKS: dict[str, tuple[str, Callable[..., dict[str, Any]]]] = {}
_ENTRY_POINTS_LOADED = False


def register_backend(
    name: str, *, config: type[BackendConfig], needs: Iterable[str]
):
    """Class decorator that registers a backend under ``name``.

    Parameters
    ----------
    name : str
        The name experiments use, e.g. ``"odometry"``.
    config : type of BackendConfig
        The backend's pydantic config class.
    needs : iterable of str
        What the backend requires of a log, a subset of :data:`toolkit.backend.NEEDS`.
    """
    needs = frozenset(needs)
    unknown = needs - set(NEEDS)
    if unknown:
        raise ValueError(f"backend {name!r}: unknown needs {sorted(unknown)}; choose from {NEEDS}")

    def decorate(cls: type[Backend]) -> type[Backend]:
        if name in _REGISTRY and _REGISTRY[name] is not cls:
            raise ValueError(f"backend name {name!r} is already registered by {_REGISTRY[name]}")
        cls.name, cls.Config, cls.needs = name, config, needs
        _REGISTRY[name] = cls
        return cls

    return decorate


def register_benchmark(name: str, description: str):
    """Decorator that registers a backend's benchmark for ``slamkit bench NAME``.

    The decorated function runs with no arguments (every parameter has a default; ``slamkit
    bench NAME -p key=value`` sets them) and returns a dict of figures: absolute figures, and
    the ratio to a reference implementation where one runs here.
    """

    def decorate(fn: Callable[..., dict[str, Any]]) -> Callable[..., dict[str, Any]]:
        if name in _BENCHMARKS and _BENCHMARKS[name][1] is not fn:
            raise ValueError(f"benchmark name {name!r} is already registered")
        _BENCHMARKS[name] = (description, fn)
        return fn

    return decorate


def available_benchmarks() -> dict[str, tuple[str, Callable[..., dict[str, Any]]]]:
    """Benchmarks registered by backends, ``name -> (description, function)``."""
    load_entry_points()
    return dict(sorted(_BENCHMARKS.items()))


def load_entry_points() -> None:
    """Import every ``slamkit.backends`` entry point once; a broken plugin is logged, not fatal."""
    global _ENTRY_POINTS_LOADED
    if _ENTRY_POINTS_LOADED:
        return
    _ENTRY_POINTS_LOADED = True
    for ep in entry_points(group=ENTRY_POINT_GROUP):
        try:
            obj = ep.load()
        except Exception as exc:  # a third-party plugin must not break slamkit
            log.warning("could not load slamkit backend plugin %r (%s): %s", ep.name, ep.value, exc)
            continue
        if isinstance(obj, type) and issubclass(obj, Backend) and obj.name not in _REGISTRY:
            log.warning("plugin %r gives class %s that is not registered", ep.name, obj.__name__)


def available_backends() -> dict[str, type[Backend]]:
    """All registered backends by name, entry points included."""
    load_entry_points()
    return dict(sorted(_REGISTRY.items()))


def get_backend(name: str) -> type[Backend]:
    """The backend class registered under ``name``; suggests the closest name when unknown."""
    backends = available_backends()
    if name not in backends:
        close = difflib.get_close_matches(name, backends, n=1)
        hint = f"; did you mean {close[0]!r}?" if close else ""
        raise UnknownNameError(
            f"unknown backend {name!r}{hint} (available: {', '.join(backends) or 'none'})"
        )
    return backends[name]


def make_backend(name: str, params: dict | None = None) -> Backend:
    """Build a backend from its name and a parameter dict, validating the parameters."""
    from toolkit.config.validation import validate_model

    cls = get_backend(name)
    config = validate_model(cls.Config, params or {}, where=f"backend {name!r} params")
    return cls(config)


__all__ = [
    "ENTRY_POINT_GROUP",
    "available_backends",
    "available_benchmarks",
    "get_backend",
    "load_entry_points",
    "make_backend",
    "register_backend",
    "register_benchmark",
]
