"""slamkit compare's statistics: complete blocks, Wilcoxon, Friedman, average ranks, Nemenyi CD."""

import numpy as np
import pytest
from scipy import stats

from evaluation.align import EvaluationError
from evaluation.statistics import compare_backends, nemenyi_cd, score_matrix


def _rows(table, seeds=(0, 1)):
    """Rows of {dataset: {backend: ate}}; each seed gets the value ± 0.001."""
    out = []
    for dataset, scores in table.items():
        for backend, value in scores.items():
            for s in seeds:
                out.append({"dataset": dataset, "backend": backend, "seed": s, "status": "ok",
                            "metrics": {"ate_rmse": value + (0.001 if s else -0.001)}})
    return out


def test_score_matrix_means_seeds_and_keeps_complete_blocks():
    rows = _rows({"a": {"x": 1.0, "y": 2.0}, "b": {"x": 3.0}})
    rows.append({"dataset": "a", "backend": "x", "seed": 5, "status": "failed", "metrics": {}})
    datasets, backends, scores, dropped = score_matrix(rows, "ate_rmse")
    assert datasets == ["a"] and backends == ["x", "y"] and dropped == ["b"]
    np.testing.assert_allclose(scores, [[1.0, 2.0]])


def test_nemenyi_cd_matches_demsars_table():
    # Demšar 2006, Table 5(a): q_0.05 = 2.343 for k = 3, 3.164 for k = 10.
    assert nemenyi_cd(3, 10) == pytest.approx(2.343 * np.sqrt(3 * 4 / 60), rel=1e-3)
    assert nemenyi_cd(10, 30) == pytest.approx(3.164 * np.sqrt(10 * 11 / 180), rel=1e-3)


def test_friedman_finds_a_consistent_winner_and_the_pairs_beyond_the_cd():
    rng = np.random.default_rng(0)
    table = {f"d{i}": {"best": 0.1 + 0.01 * rng.random(), "mid": 0.5 + 0.01 * rng.random(),
                       "worst": 1.0 + 0.01 * rng.random()} for i in range(12)}
    result = compare_backends(_rows(table), backends=["worst", "mid", "best"])
    assert result.test == "friedman" and result.significant
    assert result.average_ranks == {"worst": 3.0, "mid": 2.0, "best": 1.0}
    expected = stats.friedmanchisquare(*result.scores.T)
    assert result.p_value == pytest.approx(expected.pvalue)
    assert result.critical_difference == pytest.approx(nemenyi_cd(3, 12))
    assert ("best", "worst") in result.different_pairs
    assert "significant at" in result.message() and "not significant" not in result.message()


def test_noise_is_said_to_be_not_significant():
    rng = np.random.default_rng(1)
    table = {f"d{i}": {b: rng.random() for b in ("p", "q", "r")} for i in range(6)}
    result = compare_backends(_rows(table))
    assert not result.significant and result.different_pairs == []
    assert "not significant" in result.message()


def test_two_backends_use_the_wilcoxon_signed_rank_test():
    table = {f"d{i}": {"a": 1.0 + i, "b": 1.5 + i * 1.1} for i in range(8)}
    result = compare_backends(_rows(table))
    assert result.test == "wilcoxon" and result.significant  # a is lower on all 8
    expected = stats.wilcoxon(result.scores[:, 0], result.scores[:, 1])
    assert result.p_value == pytest.approx(expected.pvalue)
    assert result.average_ranks == {"a": 1.0, "b": 2.0}
    assert "a is better" in result.message()


def test_identical_backends_are_not_significant():
    table = {f"d{i}": {"a": 1.0 + i, "b": 1.0 + i} for i in range(5)}
    result = compare_backends(_rows(table))
    assert result.p_value == 1.0 and not result.significant


def test_too_little_to_compare_raises():
    with pytest.raises(EvaluationError, match="two or more backends"):
        compare_backends(_rows({"a": {"x": 1.0}, "b": {"x": 2.0}}))
    with pytest.raises(EvaluationError, match="two or more datasets"):
        compare_backends(_rows({"a": {"x": 1.0, "y": 2.0}}))
