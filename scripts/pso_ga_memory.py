"""Peak memory of the ``pso-ga`` backend against log length (docs/pso-ga.md).

Usage: python scripts/pso_ga_memory.py [LOG_FILE] [STEPS ...]
(defaults: freiburg-079-corrected.log.gz under the data path; 500 1000 2000 4791 steps)

Each length runs in a fresh process (the log's first STEPS steps, full backend, seed 0); the
peak RSS is the kernel's high-water mark while the backend ran, reset after the log was read
and the kernels compiled on a short warm-up, as the runner measures it. Prints a Markdown
table: steps, log size in memory, peak RSS, RSS before the run, wall time, global searches.
"""

from __future__ import annotations

import multiprocessing as mp
import sys
import time
from pathlib import Path

import numpy as np


def measure(path: str, steps: int) -> dict:
    import backends  # noqa: F401
    from backends.pso_ga import PsoGaBackend, PsoGaConfig
    from toolkit.io import read_carmen
    from toolkit.memory import peak_rss_mb, reset_peak, rss_mb

    log = read_carmen(path).head(steps)
    PsoGaBackend(PsoGaConfig(generations=1)).run(log.head(200), np.random.default_rng(0))
    size = (log.scans.ranges.nbytes + log.odometry.nbytes) / 2**20
    before = rss_mb()
    reset_peak()
    started = time.perf_counter()
    est = PsoGaBackend(PsoGaConfig()).run(log, np.random.default_rng(0))
    return {"steps": len(log), "log_mb": size, "peak_mb": peak_rss_mb(), "before_mb": before,
            "wall_s": time.perf_counter() - started,
            "global_runs": len(est.diagnostics["global_runs"])}


def main() -> None:
    from toolkit.datapath import resolve_data_path

    name = sys.argv[1] if len(sys.argv) > 1 else "freiburg-079-corrected.log.gz"
    path = Path(name) if Path(name).is_file() else resolve_data_path() / "carmen" / name
    lengths = [int(a) for a in sys.argv[2:]] or [500, 1000, 2000, 4791]
    print(f"{path.name}\n")
    print("| steps | log in memory (MiB) | peak RSS (MiB) | RSS before (MiB) | wall (s) "
          "| global searches |")
    print("|---:|---:|---:|---:|---:|---:|")
    ctx = mp.get_context("spawn")
    for steps in lengths:
        with ctx.Pool(1) as pool:
            r = pool.apply(measure, (str(path), steps))
        print(f"| {r['steps']} | {r['log_mb']:.1f} | {r['peak_mb']:.0f} | {r['before_mb']:.0f} "
              f"| {r['wall_s']:.1f} | {r['global_runs']} |", flush=True)


if __name__ == "__main__":
    main()
