"""Fixture factories shared by the tests (evo's test/helpers.py pattern)."""

from __future__ import annotations

import os
import subprocess
import sys
import textwrap
from pathlib import Path

import numpy as np

from toolkit.types import Log, LogMetadata, Trajectory

ROOT = Path(__file__).resolve().parent.parent
PLUGINS = Path(__file__).resolve().parent / "plugins"


def random_walk(n: int = 200, seed: int = 0, step: float = 0.3) -> Trajectory:
    """A smooth random planar trajectory of ``n`` poses."""
    rng = np.random.default_rng(seed)
    inc = np.column_stack([rng.uniform(0.5, 1.0, n - 1) * step, rng.normal(0, 0.02, n - 1),
                           rng.normal(0, 0.1, n - 1)])
    return Trajectory.from_increments(np.arange(n) * 0.1, inc, np.array([1.0, -2.0, 0.3]))


def log_from_reference(reference: Trajectory, odometry_noise: float = 0.0, seed: int = 0) -> Log:
    """A scan-less log whose odometry is the reference's increments plus optional noise."""
    rng = np.random.default_rng(seed)
    odometry = reference.increments() + rng.normal(0, odometry_noise, (len(reference) - 1, 3))
    return Log(reference.stamps, odometry, LogMetadata("synthetic", "test"),
               reference=reference, initial_pose=reference.poses[0])


def write_experiment(tmp_path: Path, body: str, name: str = "exp.yaml") -> Path:
    """Write an experiment YAML (``output`` defaults to tmp_path/out)."""
    text = textwrap.dedent(body)
    if "output:" not in text:
        text = f"output: {tmp_path / 'out'}\n" + text
    path = tmp_path / name
    path.write_text(text)
    return path


def slamkit(*args: str, plugins: bool = False, timeout: float = 300, **popen) -> subprocess.CompletedProcess:
    """Run the installed ``slamkit`` console script; with ``plugins``, the test plugin is on the path."""
    env = dict(popen.pop("env", os.environ))
    if plugins:
        env["PYTHONPATH"] = os.pathsep.join(filter(None, [str(PLUGINS), env.get("PYTHONPATH")]))
    exe = Path(sys.executable).parent / "slamkit"
    return subprocess.run([str(exe), *args], capture_output=True, text=True, env=env,
                          timeout=timeout, cwd=popen.pop("cwd", ROOT), **popen)


def write_raw_carmen(path: Path, n_scans: int = 20, beams: int = 180) -> Path:
    """A small raw CARMEN log (FLASER only, odometry in the scans' odom fields)."""
    lines = []
    for k in range(n_scans):
        x, y, th = 0.1 * k, 0.0, 0.01 * k
        ranges = " ".join(["2.5"] * beams)
        lines.append(f"FLASER {beams} {ranges} {x} {y} {th} {x} {y} {th} {k * 0.1} host {k * 0.1}")
    path.write_text("\n".join(lines) + "\n")
    return path
