"""Ranking backends across logs with the tests a reviewer accepts (Demšar, JMLR 7, 2006).

The datasets are the samples: each backend's score on a dataset is its mean over the ok seeds,
and only datasets on which every compared backend has a score enter (complete blocks).

* Two backends: the paired Wilcoxon signed-rank test (Demšar section 3.1.3).
* Several: the Friedman test on the ranks within each dataset, the average ranks, and the
  Nemenyi critical difference ``CD = q_α sqrt(k (k + 1) / (6 N))`` (section 3.2.2), with
  ``q_α`` the studentized range quantile over √2 (Demšar's Table 5).

Lower scores are better (ATE, RPE); rank 1 is the best. Results that are not significant say so.
"""

from __future__ import annotations

import math
from collections import defaultdict
from dataclasses import dataclass, field
from typing import Any, Iterable

import numpy as np
from scipy import stats

from evaluation.align import EvaluationError


@dataclass
class Comparison:
    """What :func:`compare_backends` found.

    Attributes
    ----------
    metric : str
    datasets, backends : list of str
        The complete blocks compared, and the backends in the order given.
    scores : ndarray, shape (N, k)
        Mean over seeds of ``metric`` per dataset and backend.
    test : str
        ``wilcoxon`` or ``friedman``.
    statistic, p_value : float
    alpha : float
    significant : bool
        ``p_value < alpha``.
    average_ranks : dict of str to float
        Over the datasets, rank 1 the lowest score.
    critical_difference : float or None
        Nemenyi CD at ``alpha`` (Friedman only).
    different_pairs : list of (str, str)
        Pairs whose average ranks differ by more than the CD (only when the Friedman test is
        significant), or the two backends when the Wilcoxon test is.
    dropped : list of str
        Datasets left out because a backend has no ok run there.
    """

    metric: str
    datasets: list[str]
    backends: list[str]
    scores: np.ndarray
    test: str
    statistic: float
    p_value: float
    alpha: float
    significant: bool
    average_ranks: dict[str, float]
    critical_difference: float | None = None
    different_pairs: list[tuple[str, str]] = field(default_factory=list)
    dropped: list[str] = field(default_factory=list)

    def message(self) -> str:
        """One sentence a results section can quote."""
        n, k = len(self.datasets), len(self.backends)
        head = (f"{self.test} test on {self.metric} over {n} datasets, {k} backends: "
                f"p = {self.p_value:.3g}")
        if not self.significant:
            return f"{head}, not significant at α = {self.alpha}: no ranking is supported."
        if self.test == "wilcoxon":
            better = min(self.average_ranks, key=self.average_ranks.get)
            return f"{head}, significant at α = {self.alpha}: {better} is better."
        pairs = ", ".join(f"{a} < {b}" for a, b in self.different_pairs) or "none"
        return (f"{head}, significant at α = {self.alpha}; Nemenyi CD = "
                f"{self.critical_difference:.3f}; pairs that differ: {pairs}.")

    def as_dict(self) -> dict[str, Any]:
        """JSON-ready figures."""
        return {"metric": self.metric, "test": self.test, "datasets": self.datasets,
                "backends": self.backends, "statistic": self.statistic,
                "p_value": self.p_value, "alpha": self.alpha, "significant": self.significant,
                "average_ranks": self.average_ranks,
                "critical_difference": self.critical_difference,
                "different_pairs": [list(p) for p in self.different_pairs],
                "dropped_datasets": self.dropped, "message": self.message()}


def score_matrix(rows: Iterable[dict[str, Any]], metric: str, backends: list[str] | None = None,
                 ) -> tuple[list[str], list[str], np.ndarray, list[str]]:
    """Mean over ok seeds of ``metric`` per (dataset, backend), complete blocks only.

    Returns
    -------
    datasets : list of str
    backends : list of str
        ``backends`` if given, else every backend with an ok run, in first-appearance order.
    scores : ndarray, shape (N, k)
    dropped : list of str
        Datasets without a score for every backend.
    """
    values: dict[tuple[str, str], list[float]] = defaultdict(list)
    order_ds: dict[str, None] = {}
    order_be: dict[str, None] = {}
    for row in rows:
        value = (row.get("metrics") or {}).get(metric)
        if row.get("status") != "ok" or value is None or not math.isfinite(value):
            continue
        values[(row["dataset"], row["backend"])].append(float(value))
        order_ds[row["dataset"]] = None
        order_be[row["backend"]] = None
    chosen = list(backends) if backends else list(order_be)
    complete = [d for d in order_ds if all((d, b) in values for b in chosen)]
    dropped = [d for d in order_ds if d not in complete]
    scores = np.array([[np.mean(values[(d, b)]) for b in chosen] for d in complete],
                      dtype=float).reshape(len(complete), len(chosen))
    return complete, chosen, scores, dropped


def nemenyi_cd(k: int, n: int, alpha: float = 0.05) -> float:
    """Nemenyi critical difference of average ranks, ``q_α sqrt(k (k + 1) / (6 N))``."""
    q = stats.studentized_range.ppf(1.0 - alpha, k, np.inf) / math.sqrt(2.0)
    return float(q * math.sqrt(k * (k + 1) / (6.0 * n)))


def compare_backends(rows: Iterable[dict[str, Any]], metric: str = "ate_rmse",
                     backends: list[str] | None = None, alpha: float = 0.05) -> Comparison:
    """Rank backends across datasets and test whether the ranking is significant.

    Raises
    ------
    EvaluationError
        Fewer than two backends, or fewer than two complete datasets.
    """
    datasets, names, scores, dropped = score_matrix(rows, metric, backends)
    if len(names) < 2:
        raise EvaluationError(f"compare needs two or more backends with ok runs; got {names}")
    if len(datasets) < 2:
        raise EvaluationError(f"compare needs two or more datasets on which every backend has "
                              f"an ok {metric!r}; got {datasets} (dropped: {dropped})")
    ranks = np.apply_along_axis(stats.rankdata, 1, scores)
    average = {b: float(r) for b, r in zip(names, ranks.mean(axis=0))}
    if len(names) == 2:
        diff = scores[:, 0] - scores[:, 1]
        result = stats.wilcoxon(scores[:, 0], scores[:, 1]) if np.any(diff) else None
        statistic = float(result.statistic) if result is not None else 0.0
        p_value = float(result.pvalue) if result is not None else 1.0
        significant = p_value < alpha
        return Comparison(metric, datasets, names, scores, "wilcoxon", statistic, p_value,
                          alpha, significant, average,
                          different_pairs=[tuple(names)] if significant else [], dropped=dropped)
    statistic, p_value = stats.friedmanchisquare(*scores.T)
    cd = nemenyi_cd(len(names), len(datasets), alpha)
    significant = bool(p_value < alpha)
    pairs = []
    if significant:
        by_rank = sorted(names, key=average.get)
        pairs = [(a, b) for i, a in enumerate(by_rank) for b in by_rank[i + 1:]
                 if average[b] - average[a] > cd]
    return Comparison(metric, datasets, names, scores, "friedman", float(statistic),
                      float(p_value), alpha, significant, average, cd, pairs, dropped)
