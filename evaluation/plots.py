"""Figures of one run: trajectories over the reference, the map, and an optimiser's convergence.

Plotting lives in the evaluation layer (never in the core) and uses matplotlib's Agg backend,
so it works without a display.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from toolkit.grid import CountGrid, occupancy_probability  # noqa: E402
from toolkit.types import Trajectory  # noqa: E402

#: Diagnostics keys holding a per-generation (or per-iteration) series, and their labels.
CONVERGENCE_KEYS = {"best_fitness": "best", "median_fitness": "median"}


def plot_trajectories(trajectories: Mapping[str, Trajectory], path: Path, title: str = "") -> Path:
    """Overlay trajectories (e.g. reference, aligned estimate, odometry) in the plane."""
    fig, ax = plt.subplots(figsize=(7, 7))
    for label, traj in trajectories.items():
        ax.plot(traj.xy[:, 0], traj.xy[:, 1], lw=1.0, label=label)
    _finish(ax, title, "x [m]", "y [m]", equal=True)
    return _save(fig, path)


def plot_map(grid: CountGrid, trajectories: Mapping[str, Trajectory], path: Path,
             title: str = "") -> Path:
    """The occupancy map (free white, occupied black, unknown grey) with trajectories on top."""
    prob = occupancy_probability(grid)
    image = np.where(np.isnan(prob), 0.5, 1.0 - prob)
    h, w = image.shape
    x0, y0 = grid.spec.origin
    extent = (x0, x0 + w * grid.spec.resolution, y0, y0 + h * grid.spec.resolution)
    fig, ax = plt.subplots(figsize=(8, 8 * h / max(w, 1) + 0.5))
    ax.imshow(image, cmap="gray", vmin=0, vmax=1, origin="lower", extent=extent,
              interpolation="nearest")
    for label, traj in trajectories.items():
        ax.plot(traj.xy[:, 0], traj.xy[:, 1], lw=0.8, label=label)
    _finish(ax, title, "x [m]", "y [m]", equal=True)
    return _save(fig, path)


def plot_landmark_map(trajectories: Mapping[str, Trajectory],
                      landmarks: Mapping[str, np.ndarray], path: Path, title: str = "") -> Path:
    """Trajectories as lines and landmark maps as markers, e.g. a filter's map over the
    reference one (each ``landmarks`` value has shape (L, 2), metres)."""
    fig, ax = plt.subplots(figsize=(8, 8))
    for label, traj in trajectories.items():
        ax.plot(traj.xy[:, 0], traj.xy[:, 1], lw=0.8, label=label)
    for (label, xy), marker in zip(landmarks.items(), "o+x^sv"):
        xy = np.asarray(xy, dtype=float).reshape(-1, 2)
        filled = marker in "o^sv"
        ax.scatter(xy[:, 0], xy[:, 1], s=22, marker=marker, label=label, zorder=3,
                   facecolors="none" if filled else None, edgecolors="k" if filled else None,
                   c=None if filled else "C3")
    _finish(ax, title, "x [m]", "y [m]", equal=True)
    return _save(fig, path)


def plot_critical_difference(average_ranks: Mapping[str, float], cd: float, path: Path,
                             title: str = "") -> Path:
    """Demšar's critical-difference diagram: backends at their average ranks (1 the best),
    the Nemenyi CD as a bar, and thick lines joining groups whose ranks lie within one CD."""
    names = sorted(average_ranks, key=average_ranks.get)
    ranks = [average_ranks[n] for n in names]
    k = len(names)
    fig, ax = plt.subplots(figsize=(8, 1.2 + 0.35 * k))
    ax.set_xlim(0.5, k + 0.5)
    ax.set_ylim(-(k + 1), 2)
    ax.axhline(0, color="k", lw=1)
    for i, (name, rank) in enumerate(zip(names, ranks)):
        ax.plot([rank, rank], [0, -(i + 1)], color="C0", lw=0.8)
        ax.text(rank, -(i + 1), f" {name} ({rank:.2f})", va="center", fontsize="small")
    ax.plot([1, 1 + cd], [1.2, 1.2], color="k", lw=2)
    ax.text(1 + cd / 2, 1.5, f"CD = {cd:.2f}", ha="center", fontsize="small")
    reach = -1
    for i in range(k):
        j = max(j for j in range(i, k) if ranks[j] - ranks[i] <= cd)
        if j > i and j > reach:
            ax.plot([ranks[i], ranks[j]], [0.4 + 0.15 * i, 0.4 + 0.15 * i], color="C3", lw=3)
            reach = j
    ax.set_yticks([])
    _finish(ax, title, "average rank (1 = best)", "")
    return _save(fig, path)


def plot_convergence(series: Mapping[str, Sequence[float]], path: Path, title: str = "",
                     ylabel: str = "fitness F (lower is better)",
                     xlabel: str = "generation") -> Path:
    """One line per series against its index: fitness per generation (the Duckett paper's
    Fig. 4), or any per-step series such as a particle filter's N_eff."""
    fig, ax = plt.subplots(figsize=(7, 4))
    for label, values in series.items():
        ax.plot(np.arange(len(values)), values, label=label)
    _finish(ax, title, xlabel, ylabel)
    return _save(fig, path)


def convergence_series(diagnostics: Mapping) -> dict[str, list[float]]:
    """The convergence series a backend's diagnostics hold (empty if none)."""
    return {label: list(diagnostics[key]) for key, label in CONVERGENCE_KEYS.items()
            if isinstance(diagnostics.get(key), list) and diagnostics[key]}


def _finish(ax, title: str, xlabel: str, ylabel: str, equal: bool = False) -> None:
    ax.set_xlabel(xlabel)
    ax.set_ylabel(ylabel)
    if title:
        ax.set_title(title)
    if equal:
        ax.set_aspect("equal", adjustable="datalim")
    if ax.get_legend_handles_labels()[0]:
        ax.legend(loc="best", fontsize="small")
    ax.grid(True, alpha=0.3)


def _save(fig, path: Path) -> Path:
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    plt.close(fig)
    return path
