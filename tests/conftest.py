"""Shared fixtures. Shared-data tests skip locally when the logs are absent, but fail under CI."""

from __future__ import annotations

from pathlib import Path

import pytest
from hypothesis import settings

from toolkit.datapath import in_ci, resolve_data_path

# No per-example deadline: a loaded 2-core CI machine must not turn slowness into failures.
settings.register_profile("slamkit", deadline=None)
settings.load_profile("slamkit")


@pytest.fixture(scope="session")
def shared_data() -> Path:
    """The data path holding ``carmen/*.log.gz``; fails loudly under ``CI=true`` if absent."""
    path = resolve_data_path()
    if not (path / "carmen").is_dir():
        msg = f"shared data not found at {path} (set SLAMKIT_DATA)"
        if in_ci():
            pytest.fail(msg + " — under CI=true this is an error, not a skip")
        pytest.skip(msg)
    return path
