"""Shared fixtures. Shared-data tests skip locally when the logs are absent, but fail under CI."""

from __future__ import annotations

from pathlib import Path

import pytest

from toolkit.datapath import in_ci, resolve_data_path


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
