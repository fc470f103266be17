"""Heavy optional dependencies: imported where used, with an error that says what to install."""

import subprocess
import sys

import pytest

from toolkit.datapath import in_ci
from toolkit.errors import MissingDependencyError
from toolkit.optional import require


def test_missing_package_error_names_what_to_install():
    with pytest.raises(MissingDependencyError, match="pip install no-such-slam-lib"):
        require("no-such-slam-lib")


def test_open3d_hint_names_the_system_library(monkeypatch):
    import builtins

    real_import = builtins.__import__

    def fake_import(name, *args, **kwargs):
        if name == "open3d":
            raise ImportError("libusb-1.0.so.0: cannot open shared object file")
        return real_import(name, *args, **kwargs)

    monkeypatch.delitem(sys.modules, "open3d", raising=False)
    monkeypatch.setattr(builtins, "__import__", fake_import)
    with pytest.raises(MissingDependencyError, match="libusb-1.0-0"):
        require("open3d")


def test_core_import_does_not_pull_in_heavy_packages():
    code = ("import sys, toolkit.cli.app, toolkit.runner.sweep, backends, evaluation.metrics;"
            "print(sorted(m for m in ('open3d', 'gtsam', 'kiss_icp', 'filterpy') if m in sys.modules))")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert out.stdout.strip() == "[]"


@pytest.mark.parametrize("module", ["open3d", "gtsam", "kiss_icp", "filterpy"])
def test_backend_libraries_import_after_setup(module):
    """`make test` installs them (and libusb-1.0-0 for open3d); under CI a failure is an error."""
    try:
        require(module)
    except MissingDependencyError as exc:
        if in_ci():
            raise
        pytest.skip(str(exc))
