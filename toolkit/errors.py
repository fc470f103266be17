"""The one exception root of slamkit and its subclasses.

The CLI turns any :class:`SlamkitError` into a one-line message and exit code 1; anything
else is a bug and keeps its traceback.
"""

from __future__ import annotations


class SlamkitError(Exception):
    """Root of every error slamkit raises on purpose."""


class LogFormatError(SlamkitError):
    """A data file is malformed; the message names the file and line.

    Parameters
    ----------
    path : str
        File being read.
    line : int or None
        1-based line number of the offending line, if known.
    reason : str
        What is wrong.
    """

    def __init__(self, path: str, line: int | None, reason: str):
        self.path = str(path)
        self.line = line
        self.reason = reason
        where = f"{self.path}:{line}" if line is not None else self.path
        super().__init__(f"{where}: {reason}")


class ConfigError(SlamkitError):
    """An experiment or backend configuration is invalid; the message names the field."""


class DatasetNotFoundError(SlamkitError):
    """A dataset named in an experiment or the registry cannot be found on disk."""


class UnknownNameError(SlamkitError):
    """A backend, dataset, world or benchmark name is not known; suggests the closest."""


class MissingDependencyError(SlamkitError):
    """An optional package (gtsam, filterpy, open3d, kiss-icp, ...) is not installed."""


class NotApplicableError(SlamkitError):
    """A backend cannot run on a dataset because the log lacks what the backend needs."""
