"""The figures of docs/pso-ga.md: a map before and after a loop closure, and Fig. 11's curves.

Usage: python scripts/pso_ga_figures.py [LOG] [OUT_DIR] [SEED]
LOG: a CARMEN file (or its name under the data path's carmen/), or ``sim:WORLD`` for a
simulated world with heading drift (wheel noise 0.01, heading bias -0.005 rad/m, as the loop
closure test uses); defaults ``sim:office-loop``, docs/figures/pso-ga, 0.

The full ``pso-ga`` backend runs on the log; at its first global search that improved its
population's best fitness (step ``k``), the full backend runs again (with the full log's
search cube) on the first ``k`` steps, which is the map "before", and on the first ``k + 1``
steps, whose last act is that global search: its poses of steps ``0 .. k - 1`` are the map
"after". Both runs draw the same random numbers up to step ``k``. The best Eq. 6 and Eq. 7
per generation of that global search are the paper's Fig. 11, beside the same global search
with ``elitism: true``. Prints the ATE of both heads and where the figures went.
"""

from __future__ import annotations

import json
import sys
from pathlib import Path

import numpy as np

import backends  # noqa: F401  (registers the built-in backends)
from backends.pso_ga import PsoGaBackend, PsoGaConfig
from evaluation import plots
from evaluation.ate import ate
from toolkit.datapath import resolve_data_path
from toolkit.grid import count_grid, prepare_beams
from toolkit.io import read_carmen
from toolkit.sim import SimulationConfig, simulate
from toolkit.types import Log, Trajectory


def load(spec: str) -> Log:
    """The log ``spec`` names (see the module docstring)."""
    if spec.startswith("sim:"):
        drift = SimulationConfig(wheel_noise=0.01, heading_bias=-0.005)
        return simulate(spec[4:], seed=0, config=drift, name=f"{spec[4:]}-drift")
    path = Path(spec)
    return read_carmen(path if path.is_file() else resolve_data_path() / "carmen" / spec)


def main(log_file: str = "sim:office-loop", out: str = "docs/figures/pso-ga",
         seed: int = 0) -> None:
    log = load(log_file)
    path = log_file
    name = log.metadata.name
    out_dir = Path(out)
    out_dir.mkdir(parents=True, exist_ok=True)
    full = PsoGaBackend(PsoGaConfig()).run(log, np.random.default_rng(seed))
    diag = full.diagnostics
    improved = [i for i, h in enumerate(diag["global_fitness"]) if h[-1] != h[0]]
    if not improved:
        raise SystemExit(f"no global search improved its fitness on {path}")
    k, start, forced = diag["global_runs"][improved[0]]
    history = np.array(diag["global_fitness"][improved[0]])
    cube = dict(zip(("max_dx", "max_dy", "max_dtheta"), diag["bounds"]))
    head = log.head(k)
    before = PsoGaBackend(PsoGaConfig(**cube)).run(head, np.random.default_rng(seed))
    after = PsoGaBackend(PsoGaConfig(**cube)).run(log.head(k + 1), np.random.default_rng(seed))
    if (len(before.diagnostics["global_runs"]) != improved[0]
            or len(after.diagnostics["global_runs"]) != improved[0] + 1):
        raise SystemExit("the shortened runs did not repeat the full run's global searches")
    np.testing.assert_array_equal(before.trajectory.poses[:start + 1],
                                  after.trajectory.poses[:start + 1])
    beams = prepare_beams(head.scans, beam_step=2, range_cut=8.0)
    figures = []
    for label, est in (("before", before.trajectory), ("after", after.trajectory)):
        est = Trajectory(est.stamps[:k], est.poses[:k])
        grid = count_grid(est.poses, beams, resolution=0.05)
        err = ate(head.reference, est).rmse
        window = Trajectory(est.stamps[start:], est.poses[start:])
        figures.append(plots.plot_map(
            grid, {"reference": head.reference, label: est, "GA window": window},
            out_dir / f"{name}-map-{label}.png",
            f"{name}, steps 0-{k - 1}, {label} the global search at step {k} "
            f"(ATE {err:.2f} m)"))
        print(f"{label}: ATE {err:.3f} m over steps 0-{k - 1}")
    elite = PsoGaBackend(PsoGaConfig(elitism=True, **cube)).run(log.head(k + 1),
                                                                np.random.default_rng(seed))
    if elite.diagnostics["global_runs"][improved[0]][:2] != [k, start]:
        raise SystemExit("the elitist run's global searches differ before step k")
    elite_history = np.array(elite.diagnostics["global_fitness"][improved[0]])
    kind = "forced" if forced else "loop"
    for col, eq, ylabel in ((0, "eq6", "observations per occupied cell (higher is better)"),
                            (1, "eq7", "-W1 conflicts - W2 distance (higher is better)")):
        figures.append(plots.plot_convergence(
            {"as in the paper": history[:, col].tolist(),
             "elitism: true": elite_history[:, col].tolist()}, out_dir / f"{name}-{eq}.png",
            f"{name}: {eq.replace('eq', 'Eq. ')}, best of the population "
            f"({kind} at step {k}, window {start}-{k})", ylabel=ylabel))
    (out_dir / f"{name}-fig11.json").write_text(json.dumps(
        {"log": str(log_file), "seed": seed, "step": k, "window_start": start,
         "forced": bool(forced), "eq6": history[:, 0].tolist(), "eq7": history[:, 1].tolist(),
         "elitism_eq6": elite_history[:, 0].tolist(),
         "elitism_eq7": elite_history[:, 1].tolist()}))
    for f in figures:
        print("wrote", f)


if __name__ == "__main__":
    main(*sys.argv[1:3], *(int(a) for a in sys.argv[3:4]))
