"""How crisp each backend's map is beside the reference's: mean map entropy, no reference needed.

Usage::

    python scripts/map_sharpness.py results/quickstart --logs freiburg-079,edmonton
    python scripts/map_sharpness.py results/quickstart --backends gtsam-pose-graph,rbpf

For every shared log (``--logs``, default all six), the map of the log's own reference
trajectory and the map of each backend's run per seed that the results folder's comparison
table takes (the latest finished one, ``runs/LOG/BACKEND/seed-*/trajectory.tum``) are scored
with :func:`evaluation.map_entropy.trajectory_map_entropy` (hits within ``--range`` m, 5 cm
cells, neighbourhoods of 0.125 m). Lower is crisper.

A calibration follows: the first backend's seed-0 trajectory with white pose noise of
``--jitter`` m (and a fifth of it in rad) in each pose's own frame, seeded. Where the
reference's figure falls between two of those, the line gives the noise at which the
backend's map, blurred, would be as blurry as the reference's (linear between the two).

It measures local consistency, not shape: see the module docstring of
:mod:`evaluation.map_entropy`. See docs/gtsam-pose-graph-log.md, "Session 21".
"""

from __future__ import annotations

import argparse
from pathlib import Path

import numpy as np

from backends.rbpf.benchmark import load_log
from evaluation.map_entropy import jittered, trajectory_map_entropy
from toolkit.io.tum import read_tum
from toolkit.report import collect
from toolkit.runner.store import ResultStore

LOGS = ("intel", "aces", "freiburg-079", "fhw", "freiburg-101", "edmonton")


def table_runs(results: Path) -> dict[tuple[str, str], list[Path]]:
    """The run folders the comparison table of ``results`` takes, by (log, backend), in seed
    order: the latest finished row per seed (:meth:`ResultStore.rows`), found as the report
    finds them (:func:`collect.index_run_folders`)."""
    store = ResultStore(results, create=False)
    try:
        rows = store.rows()
    finally:
        store.close()
    folders = collect.index_run_folders(results)
    runs: dict[tuple[str, str], list[tuple[int, Path]]] = {}
    for row in rows:
        folder = folders.get(collect.run_key(row))
        if row["status"] == "ok" and folder is not None:
            runs.setdefault((row["dataset"], row["backend"]), []).append((row["seed"], folder.path))
    return {key: [path for _, path in sorted(found)] for key, found in runs.items()}


def equivalent_noise(reference: float, sigmas: list[float], figures: list[float]) -> float | None:
    """The noise (m) at which the calibration curve ``figures`` over ``sigmas`` (both (J,),
    increasing sigmas, starting at 0) reaches ``reference``, linearly between points; None
    if it lies outside the curve."""
    for (s0, f0), (s1, f1) in zip(zip(sigmas, figures), zip(sigmas[1:], figures[1:])):
        if min(f0, f1) <= reference <= max(f0, f1) and f1 != f0:
            return s0 + (reference - f0) * (s1 - s0) / (f1 - f0)
    return None


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("results", type=Path, help="a results folder of slamkit run")
    parser.add_argument("--logs", default=",".join(LOGS))
    parser.add_argument("--backends", default="gtsam-pose-graph,rbpf")
    parser.add_argument("--range", type=float, default=8.0, help="hits within this, m")
    parser.add_argument("--jitter", default="0.005,0.01,0.02,0.03",
                        help="comma-separated noise levels of the calibration, m")
    parser.add_argument("--seed", type=int, default=0)
    args = parser.parse_args()
    backends = [b for b in args.backends.split(",") if b]
    sigmas = [0.0] + [float(s) for s in args.jitter.split(",") if s]
    runs_by_log = table_runs(args.results)
    for name in args.logs.split(","):
        log = load_log(name)
        reference = trajectory_map_entropy(log.scans, log.reference.poses, args.range).mean
        print(f"{name}: reference {reference:.3f}", flush=True)
        first = None
        for backend in backends:
            runs = runs_by_log.get((name, backend), [])
            if not runs:
                print(f"  {backend}: no runs")
                continue
            poses = [read_tum(run / "trajectory.tum").poses for run in runs]
            first = poses[0] if first is None else first
            values = [trajectory_map_entropy(log.scans, p, args.range).mean for p in poses]
            print(f"  {backend}: {np.mean(values):.3f} (seeds "
                  + " ".join(f"{v:.3f}" for v in values) + ")", flush=True)
        if first is None:
            continue
        rng = np.random.default_rng(args.seed)
        curve = [trajectory_map_entropy(log.scans, jittered(first, s, s / 5.0, rng)
                                        if s > 0 else first, args.range).mean for s in sigmas]
        noise = equivalent_noise(reference, sigmas, curve)
        print(f"  {backends[0]} seed 0 with noise " + ", ".join(
            f"{s} m: {f:.3f}" for s, f in zip(sigmas, curve))
            + (f"; the reference is as blurry at {noise * 100:.1f} cm" if noise is not None
               else "; the reference lies outside this curve"), flush=True)


if __name__ == "__main__":
    main()
