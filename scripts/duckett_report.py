"""Print docs/duckett-ga.md's tables from finished results folders.

Usage: python scripts/duckett_report.py results/duckett-variants [results/duckett-freiburg079]

Reads each run's metrics (ATE) and diagnostics (the GA's own fitness before and after), never
re-computes them, and prints Markdown: mean ± std over seeds per dataset and backend label.
"""

from __future__ import annotations

import sys
from collections import defaultdict
from pathlib import Path

import numpy as np

from toolkit.runner.execute import finished_runs


def collect(folders: list[Path]) -> dict:
    table: dict = defaultdict(lambda: defaultdict(lambda: defaultdict(list)))
    for folder in folders:
        for row, diag in finished_runs(folder):
            cell = table[row["dataset"]][row["backend"]]
            cell["ate"].append(row["metrics"]["ate_rmse"])
            cell["wall"].append(row["wall_s"])
            if "final_fitness" in diag:
                cell["f_before"].append(diag["odometry_fitness"])
                cell["f_after"].append(diag["final_fitness"])
    return table


def pm(values: list[float], digits: int = 2) -> str:
    if not values:
        return "—"
    if len(values) == 1:
        return f"{values[0]:.{digits}f}"
    return f"{np.mean(values):.{digits}f} ± {np.std(values, ddof=1):.{digits}f}"


def average_ranks(table: dict) -> dict[str, float]:
    """Average rank of each GA label by mean ATE over the datasets where all labels ran."""
    ranks = defaultdict(list)
    for cells in table.values():
        labels = sorted((k for k in cells if k != "odometry"), key=lambda k: np.mean(cells[k]["ate"]))
        for rank, label in enumerate(labels, start=1):
            ranks[label].append(rank)
    return {k: float(np.mean(v)) for k, v in sorted(ranks.items(), key=lambda kv: np.mean(kv[1]))}


def main(argv: list[str]) -> None:
    table = collect([Path(a) for a in argv])
    labels = sorted({label for cells in table.values() for label in cells} - {"odometry"})
    print("| dataset | odometry ATE | " + " | ".join(f"{l} ATE" for l in labels) + " |")
    print("|---|---:|" + "---:|" * len(labels))
    for dataset, cells in table.items():
        ates = [pm(cells[l]["ate"]) if l in cells else "—" for l in labels]
        print(f"| {dataset} | {pm(cells['odometry']['ate'])} | " + " | ".join(ates) + " |")
    print("\n| dataset | backend | F before (odometry) | F after | wall s |")
    print("|---|---|---:|---:|---:|")
    for dataset, cells in table.items():
        for label in labels:
            if label in cells:
                c = cells[label]
                print(f"| {dataset} | {label} | {pm(c['f_before'], 0)} | {pm(c['f_after'], 0)} | "
                      f"{pm(c['wall'], 1)} |")
    print("\nAverage rank by mean ATE (1 = best):",
          ", ".join(f"{k} {v:.1f}" for k, v in average_ranks(table).items()))


if __name__ == "__main__":
    main(sys.argv[1:])
