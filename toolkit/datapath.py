"""Where slamkit looks for data files: ``--data-path``, ``SLAMKIT_DATA``, or ``../shared/data``."""

from __future__ import annotations

import os
from pathlib import Path

#: Repository root (the folder holding ``toolkit/``, ``data/``, ``docs/``).
PROJECT_ROOT = Path(__file__).resolve().parent.parent

#: The project's own ``data/`` folder: dataset registry and example experiments.
PROJECT_DATA = PROJECT_ROOT / "data"


def default_data_path() -> Path:
    """The data path when nothing is configured: ``../shared/data`` beside the checkout."""
    return PROJECT_ROOT.parent / "shared" / "data"


def resolve_data_path(explicit: str | os.PathLike | None = None) -> Path:
    """The data path in force.

    Parameters
    ----------
    explicit : path-like, optional
        A ``--data-path`` given on the command line; wins over the environment.

    Returns
    -------
    pathlib.Path
        ``explicit``, else ``$SLAMKIT_DATA``, else :func:`default_data_path`. Not checked for
        existence: a missing folder simply has no real logs.
    """
    if explicit:
        return Path(explicit).expanduser().resolve()
    env = os.environ.get("SLAMKIT_DATA")
    if env:
        return Path(env).expanduser().resolve()
    return default_data_path()


def in_ci() -> bool:
    """True under ``CI=true``, where missing registered data is an error, never a skip."""
    return os.environ.get("CI", "").strip().lower() in {"1", "true", "yes"}
