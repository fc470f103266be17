"""The landmark-SLAM table and figures of docs/landmark-slam.md, from a finished experiment.

Usage: python scripts/landmark_figures.py [RESULTS_DIR] [FIGURE_DIR]
(defaults ``results/landmarks`` and ``docs/figures/landmarks``). Prints, per dataset and
backend label, mean ± std over seeds of ATE RMSE, landmark count, landmarks matched to the
reference ones and their RMSE, wall time and peak memory (Markdown); then draws, for each of
:data:`FIGURE_DATASETS`, the seed-0 trajectories (aligned onto the reference) and landmark
maps of the EKF and FastSLAM label of lowest mean ATE over the reference into
FIGURE_DIR/<dataset>.png.
"""

from __future__ import annotations

import sys
from collections import defaultdict
from pathlib import Path

import numpy as np

from evaluation import plots
from evaluation.align import align_trajectory, apply_similarity, estimate_alignment
from evaluation.landmarks import reference_landmarks
from toolkit.datapath import resolve_data_path
from toolkit.datasets import load_dataset, registered_datasets
from toolkit.config.experiment import dataset_spec
from toolkit.io import read_tum
from toolkit.runner.execute import LANDMARK_FILE, finished_runs

#: Datasets drawn (the others are in the table only).
FIGURE_DATASETS = ("victoria-park", "office-loop", "long-corridor", "intel", "freiburg-079")
COLUMNS = ("ate_rmse", "landmark_count", "landmarks_matched", "landmark_rmse", "wall_s",
           "peak_rss_mb")


def table(results: Path) -> tuple[str, dict, dict]:
    """The Markdown table, ``{dataset: {label: run_dir of seed 0}}`` and the figures
    ``{(dataset, label): {column: [one value per seed]}}``."""
    values: dict = defaultdict(lambda: defaultdict(list))
    seed0: dict = defaultdict(dict)
    for row, _ in finished_runs(results):
        figures = dict(row["metrics"], wall_s=row["wall_s"], peak_rss_mb=row["peak_rss_mb"])
        for key in COLUMNS:
            values[(row["dataset"], row["backend"])][key].append(figures.get(key, np.nan))
        if row["seed"] == 0:
            seed0[row["dataset"]][row["backend"]] = Path(row["run_dir"])
    lines = ["| dataset | backend | runs | " + " | ".join(COLUMNS) + " |",
             "|---|---|---:|" + "---:|" * len(COLUMNS)]
    for (dataset, label), cols in sorted(values.items()):
        cells = [_cell(np.asarray(cols[k], dtype=float)) for k in COLUMNS]
        runs = len(cols["ate_rmse"])
        lines.append(f"| {dataset} | {label} | {runs} | " + " | ".join(cells) + " |")
    return "\n".join(lines), seed0, values


def _cell(v: np.ndarray) -> str:
    v = v[np.isfinite(v)]
    if not len(v):
        return "—"
    return f"{v.mean():.3f}" if len(v) == 1 else f"{v.mean():.3f} ± {v.std(ddof=1):.3f}"


def best_labels(dataset: str, values: dict) -> list[str]:
    """Per landmark backend (label prefix ``ekf``, ``fastslam``), its label of lowest mean ATE."""
    best: dict[str, tuple[float, str]] = {}
    for (ds, label), cols in values.items():
        family = next((f for f in ("ekf", "fastslam") if label.startswith(f)), None)
        if ds != dataset or family is None:
            continue
        mean = float(np.nanmean(cols["ate_rmse"]))
        if family not in best or mean < best[family][0]:
            best[family] = (mean, label)
    return sorted(label for _, label in best.values())


def figure(dataset: str, runs: dict, labels: list[str], out: Path) -> Path | None:
    """Seed-0 trajectories and landmark maps of ``labels`` on one dataset over its reference."""
    picked = {label: runs[label] for label in labels if label in runs}
    if not picked:
        return None
    entry = registered_datasets()[dataset]
    log = load_dataset(dataset_spec(entry.spec), resolve_data_path())
    trajectories = {"reference": log.reference}
    maps = {}
    ref_marks = reference_landmarks(log)
    if ref_marks is not None:
        maps["reference landmarks"] = ref_marks
    for label, run_dir in sorted(picked.items()):
        traj = read_tum(run_dir / "trajectory.tum")
        transform = estimate_alignment(log.reference.xy, traj.xy)
        trajectories[label] = align_trajectory(log.reference, traj)
        if (run_dir / LANDMARK_FILE).is_file():
            xy = np.loadtxt(run_dir / LANDMARK_FILE, delimiter=",", skiprows=1, ndmin=2)
            maps[f"{label} landmarks"] = apply_similarity(
                np.column_stack([xy, np.zeros(len(xy))]), *transform)[:, :2]
    return plots.plot_landmark_map(trajectories, maps, out / f"{dataset}.png",
                                   title=f"{dataset}: seed 0, aligned onto the reference")


def main(results: Path, out: Path) -> None:
    text, seed0, values = table(results)
    print(text)
    for dataset in FIGURE_DATASETS:
        if dataset not in seed0:
            continue
        path = figure(dataset, seed0[dataset], best_labels(dataset, values), out)
        if path is not None:
            print(f"wrote {path}")


if __name__ == "__main__":
    args = sys.argv[1:]
    main(Path(args[0]) if args else Path("results/landmarks"),
         Path(args[1]) if len(args) > 1 else Path("docs/figures/landmarks"))
