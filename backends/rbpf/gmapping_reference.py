"""Run an external C++ gmapping binary on a log, for ``slamkit bench rbpf -p gmapping=PATH``.

The issue's time targets are fractions of a C++ gmapping's wall time, and this machine's
speed drifts between runs by up to 70 % (docs/rbpf.md). A gmapping built here and run on
the same log right after the filter gives a ratio measured in one window. slamkit neither
ships nor builds gmapping: the binary is built outside the repository (docs/rbpf.md,
"Against gmapping in the same run", says how) and spoken to through this protocol:

``BINARY LOGFILE OUTFILE PARTICLES SEED``

- ``LOGFILE`` (written by :func:`write_gmapping_log`): line 1 ``N B max_range``; line 2 the
  ``B`` beam angles (rad, robot frame); line 3 the initial pose ``x y theta``; then ``N``
  lines ``stamp x y theta r_0 .. r_{B-1}``: the odometry pose (chained from the log's
  increments, so the CARMEN odometry trap of the shared data README is already handled by
  slamkit's reader) and the ranges, m (``>= max_range``: no return).
- ``OUTFILE``: the binary writes ``N`` lines ``x y theta``, its best particle's pose at
  every step.
- stdout: ``key value`` lines, at least ``wall_s`` (the processing loop alone, reading the
  file not counted), and ``peak_rss_mib``, the binary's own peak resident memory. Take it
  from ``VmHWM`` in ``/proc/self/status``: ``getrusage``'s ``ru_maxrss`` survives ``exec``
  on Linux, so a binary started from this Python process would report this process's
  peak.
"""

from __future__ import annotations

import subprocess
import tempfile
from pathlib import Path
from typing import Any

import numpy as np

from toolkit.types import Log, Trajectory


def write_gmapping_log(log: Log, path: Path) -> None:
    """Write ``log`` (with scans) in the text format of the module docstring to ``path``."""
    if log.scans is None:
        raise ValueError("a gmapping log needs laser scans")
    odometry = log.dead_reckoning().poses
    scans = log.scans
    lines = [f"{len(log)} {len(scans.angles)} {scans.max_range:.6f}",
             " ".join(f"{a:.9f}" for a in scans.angles),
             " ".join(f"{v:.9f}" for v in log.initial_pose)]
    for k in range(len(log)):
        x, y, t = odometry[k]
        lines.append(f"{log.stamps[k]:.6f} {x:.9f} {y:.9f} {t:.9f} "
                     + " ".join(f"{r:.4f}" for r in scans.ranges[k]))
    path.write_text("\n".join(lines) + "\n")


def parse_report(text: str, binary: str) -> dict[str, float]:
    """The ``key value`` lines of the binary's stdout (other lines ignored); ``wall_s`` and
    ``peak_rss_mib`` must be there."""
    report: dict[str, float] = {}
    for line in text.splitlines():
        parts = line.split()
        if len(parts) == 2:
            try:
                report[parts[0]] = float(parts[1])
            except ValueError:
                continue
    missing = [k for k in ("wall_s", "peak_rss_mib") if k not in report]
    if missing:
        raise RuntimeError(f"gmapping binary {binary} printed no {', '.join(missing)} "
                           f"(stdout: {text[-500:]!r})")
    return report


def run_gmapping(binary: str, log: Log, particles: int, seed: int) -> tuple[dict[str, Any],
                                                                             Trajectory]:
    """Run ``binary`` on ``log``; its report (:func:`parse_report`) and trajectory.

    Raises
    ------
    FileNotFoundError
        If ``binary`` does not exist.
    RuntimeError
        If it fails, prints no ``wall_s`` / ``peak_rss_mib``, or writes the wrong number of
        poses.
    """
    if not Path(binary).is_file():
        raise FileNotFoundError(f"gmapping binary {binary} not found (bench rbpf's 'gmapping' "
                                "parameter: build one as docs/rbpf.md describes)")
    with tempfile.TemporaryDirectory(prefix="slamkit-gmapping-") as tmp:
        log_path, out_path = Path(tmp) / "log.txt", Path(tmp) / "trajectory.txt"
        write_gmapping_log(log, log_path)
        done = subprocess.run([binary, str(log_path), str(out_path), str(particles), str(seed)],
                              capture_output=True, text=True, check=False)
        if done.returncode != 0:
            raise RuntimeError(f"gmapping binary {binary} exited with {done.returncode}: "
                               f"{done.stderr[-500:]}")
        report = parse_report(done.stdout, binary)
        poses = np.loadtxt(out_path, ndmin=2)
    if poses.shape != (len(log), 3):
        raise RuntimeError(f"gmapping binary {binary} wrote {poses.shape[0]} poses of "
                           f"{poses.shape[1] if poses.ndim == 2 else 0} values for a log of "
                           f"{len(log)} steps (need {len(log)} x 3)")
    return report, Trajectory(log.stamps.copy(), poses)
