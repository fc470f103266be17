"""The optimiser table and the N_eff figure of docs/rbpf.md, from a finished experiment.

Usage: python scripts/rbpf_table.py [RESULTS_DIR] [FIGURE_DIR]
(defaults ``results/rbpf-optimisers`` and ``docs/figures/rbpf``). For every dataset and
``rbpf`` label it prints, as mean ± std over seeds: ATE RMSE, the map metrics ``map_f`` and
``map_f1``, mean N_eff, mean distinct particles after resampling, mean overlap measure, wall
time and peak memory; then it plots N_eff per processed scan for every label on each dataset
(seed 0, running mean over 25 scans) into FIGURE_DIR/n_eff-<dataset>.png.
"""

from __future__ import annotations

import sys
from collections import defaultdict
from pathlib import Path

import numpy as np

from evaluation import plots
from toolkit.runner.execute import finished_runs

#: N_eff curves are smoothed over this many processed scans.
SMOOTH = 25
COLUMNS = ("ate_rmse", "map_f", "map_f1", "mean_n_eff", "mean_distinct", "mean_overlap",
           "wall_s", "peak_rss_mb")


def running_mean(values: np.ndarray, window: int) -> list[float]:
    """Mean over the last ``window`` values at each index (fewer at the start)."""
    sums = np.cumsum(np.concatenate([[0.0], values]))
    idx = np.arange(1, len(values) + 1)
    lo = np.maximum(idx - window, 0)
    return list((sums[idx] - sums[lo]) / (idx - lo))


def rows(results: Path):
    """(dataset, label, seed, figures, diagnostics) of every finished run under ``results``."""
    for row, diag in finished_runs(results):
        figures = dict(row["metrics"], wall_s=row["wall_s"], peak_rss_mb=row["peak_rss_mb"])
        if "n_eff" in diag:
            figures.update(mean_n_eff=float(np.mean(diag["n_eff"])),
                           mean_distinct=float(np.mean(diag["distinct"])),
                           mean_overlap=float(np.mean(diag["overlap"])))
        yield row["dataset"], row["backend"], row["seed"], figures, diag


def main(results: Path, figures: Path) -> None:
    table: dict[tuple[str, str], list[dict]] = defaultdict(list)
    curves: dict[str, dict[str, list[float]]] = defaultdict(dict)
    for dataset, label, seed, values, diag in rows(results):
        table[dataset, label].append(values)
        if seed == 0 and "n_eff" in diag:
            curves[dataset][label] = running_mean(np.asarray(diag["n_eff"]), SMOOTH)
    print("| dataset | backend | runs | " + " | ".join(COLUMNS) + " |")
    print("|---|---|---:|" + "---:|" * len(COLUMNS))
    for (dataset, label), runs in sorted(table.items()):
        cells = []
        for column in COLUMNS:
            values = [r[column] for r in runs if r.get(column) is not None]
            spread = np.std(values, ddof=1) if len(values) > 1 else 0.0  # as `slamkit table`
            cells.append(f"{np.mean(values):.3f} ± {spread:.3f}" if values else "—")
        print(f"| {dataset} | {label} | {len(runs)} | " + " | ".join(cells) + " |")
    for dataset, series in sorted(curves.items()):
        path = plots.plot_convergence(series, figures / f"n_eff-{dataset}.png",
                                      title=f"N_eff per processed scan, {dataset}, seed 0 "
                                      f"(running mean of {SMOOTH})",
                                      ylabel="N_eff (before resampling)", xlabel="scan")
        print(f"wrote {path}")


if __name__ == "__main__":
    args = sys.argv[1:]
    main(Path(args[0]) if args else Path("results/rbpf-optimisers"),
         Path(args[1]) if len(args) > 1 else Path("docs/figures/rbpf"))
