"""The shared scan matcher: likelihood grids, branch and bound, ICP, covariance, benchmark."""

from __future__ import annotations

from functools import lru_cache

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from pydantic import ValidationError

from toolkit import se2
from toolkit.errors import DatasetNotFoundError
from toolkit.scanmatch import (
    LikelihoodGrid, MatchResult, ScanMatchConfig, ScanMatcher, bench_scanmatch,
    correlative_match, icp_refine, match_scans, search_window,
)
from toolkit.scanmatch import matcher as matcher_module
from toolkit.scanmatch.correlative import search
from toolkit.scanmatch.icp import rigid_fit
from toolkit.sim import SimulationConfig, simulate

#: Guess error of the accuracy tests: 18 cm and 5.7 degrees, off the search lattice too.
PERTURBATION = np.array([0.15, -0.1, 0.1])
OFF_LATTICE = np.array([0.137, -0.093, -0.08])


@lru_cache(maxsize=None)
def _log(world: str):
    return simulate(world, seed=0, config=SimulationConfig())


def _pair(world: str, a: int, gap: int = 3):
    """Reference points of scan a, query points of scan a + gap, their true relative pose."""
    log = _log(world)
    truth = se2.between(log.reference.poses[a], log.reference.poses[a + gap])
    return log.scans.points(a), log.scans.points(a + gap), truth


def _error(truth: np.ndarray, pose: np.ndarray) -> tuple[float, float]:
    """Translation (m) and rotation (deg) error of ``pose`` against ``truth``."""
    err = se2.between(truth, pose)
    return float(np.hypot(err[0], err[1])), float(np.degrees(abs(err[2])))


# --- accuracy ---------------------------------------------------------------------------

@pytest.mark.parametrize("a", [0, 120, 240, 360, 440])
@pytest.mark.parametrize("perturbation", [PERTURBATION, OFF_LATTICE], ids=["lattice", "off"])
def test_match_scans_recovers_the_relative_pose(a, perturbation):
    ref, query, truth = _pair("office-loop", a)
    guess = se2.compose(truth, perturbation)
    result = match_scans(ref, query, guess)
    metres, degrees = _error(truth, result.pose)
    # Measured over 48 such pairs: at most 1.0 cm and 0.13 degrees.
    assert result.ok and metres < 0.015 and degrees < 0.25
    assert result.iterations > 0 and 0.4 < result.score <= 1.0


@pytest.mark.parametrize("a", [0, 240, 440])
def test_correlative_search_alone_lands_within_a_cell(a):
    ref, query, truth = _pair("office-loop", a)
    result = match_scans(ref, query, se2.compose(truth, OFF_LATTICE), ScanMatchConfig(icp="none"))
    metres, degrees = _error(truth, result.pose)
    assert result.ok and result.iterations == 0
    assert metres < 0.05 and degrees < 0.5


def test_scan_matcher_reuses_its_reference_and_matches_match_scans():
    ref, query, truth = _pair("office-loop", 240)
    matcher = ScanMatcher(ref)
    guess = se2.compose(truth, PERTURBATION)
    first, again = matcher.match(query, guess), matcher.match(query, guess)
    one_off = match_scans(ref, query, guess)
    assert np.array_equal(first.pose, again.pose) and first.score == again.score
    assert np.allclose(first.pose, one_off.pose, atol=1e-9)
    assert np.allclose(first.covariance, one_off.covariance)


# --- likelihood grid --------------------------------------------------------------------

def test_likelihood_is_one_at_reference_points_and_decays_as_the_gaussian():
    res, sigma = 0.05, 0.05
    grid = LikelihoodGrid.from_points(np.array([[1.025, -0.475]]), res, sigma)
    k = np.arange(0, 6)
    along = np.column_stack([1.025 + k * res, np.full(len(k), -0.475)])
    got = np.array([grid.score(np.zeros(3), p[None])[0] for p in along])
    want = np.exp(-((k * res) ** 2) / (2 * sigma**2))
    want[k * res > 4 * sigma] = 0.0
    assert got[0] == 1.0
    assert np.allclose(got, want, rtol=1e-6, atol=0.0)
    diagonal = grid.score(np.zeros(3), np.array([[1.025 + 2 * res, -0.475 + 2 * res]]))[0]
    assert diagonal == pytest.approx(np.exp(-8 * res**2 / (2 * sigma**2)), rel=1e-6)
    assert grid.score(np.zeros(3), np.array([[5.0, 5.0]]))[0] == 0.0


def test_a_scan_scores_one_against_itself_and_less_when_moved():
    ref, _, _ = _pair("office-loop", 100)
    grid = LikelihoodGrid.from_points(ref, 0.05, 0.05)
    moved = grid.score(np.array([[0.0, 0.0, 0.0], [0.05, 0.0, 0.0], [0.0, 0.1, 0.0],
                                 [0.0, 0.0, 0.05]]), ref)
    assert moved[0] == 1.0
    assert np.all(moved[1:] < 0.8) and np.all(moved >= 0.0)


@settings(max_examples=30)
@given(x=st.floats(-2, 2), y=st.floats(-2, 2), theta=st.floats(-np.pi, np.pi))
def test_score_is_the_mean_lookup_of_the_transformed_points(x, y, theta):
    ref, query, _ = _pair("office-loop", 60)
    grid = LikelihoodGrid.from_points(ref, 0.05, 0.05)
    pose = np.array([x, y, theta])
    rows, cols = grid.spec.cell_of(se2.transform_points(pose, query))
    inside = (rows >= 0) & (rows < grid.spec.shape[0]) & (cols >= 0) & (cols < grid.spec.shape[1])
    want = grid.values[rows[inside], cols[inside]].astype(float).sum() / len(query)
    assert grid.score(pose, query)[0] == pytest.approx(want, rel=1e-12, abs=1e-15)


# --- multi-resolution bound -------------------------------------------------------------

@settings(max_examples=25)
@given(seed=st.integers(0, 10_000), factor=st.integers(1, 7))
def test_coarse_cell_is_the_max_over_its_block_of_fine_cells(seed, factor):
    points = np.random.default_rng(seed).uniform(-1.0, 1.0, (12, 2))
    fine = LikelihoodGrid.from_points(points, 0.05, 0.04)
    coarse = fine.coarsened(factor)
    (fr, fc), (cr, cc) = fine.spec.offset, coarse.spec.offset
    padded = np.zeros((fine.values.shape[0] + 2 * factor, fine.values.shape[1] + 2 * factor))
    padded[factor:-factor, factor:-factor] = fine.values
    for r in range(coarse.values.shape[0]):
        for c in range(coarse.values.shape[1]):
            # Coarse lattice cell L covers fine lattice cells L .. L + factor - 1.
            r0, c0 = r + cr - fr + factor, c + cc - fc + factor
            assert coarse.values[r, c] == padded[r0:r0 + factor, c0:c0 + factor].max()


@settings(max_examples=40)
@given(x=st.floats(-0.5, 0.5), y=st.floats(-0.5, 0.5), theta=st.floats(-0.5, 0.5),
       factor=st.integers(2, 8))
def test_coarse_score_bounds_the_fine_score(x, y, theta, factor):
    ref, query, truth = _pair("office-loop", 200)
    fine = LikelihoodGrid.from_points(ref, 0.05, 0.05)
    poses = se2.compose(truth, np.array([[x, y, theta]]))
    assert np.all(fine.coarsened(factor).score(poses, query) >= fine.score(poses, query))


@pytest.mark.parametrize("a", [30, 200, 420])
def test_block_bounds_hold_over_the_whole_window(a):
    ref, query, truth = _pair("office-loop", a)
    config = ScanMatchConfig(window_xy=0.2, window_theta=0.05, coarse_factor=4)
    fine = LikelihoodGrid.from_points(ref, config.resolution, config.sigma)
    coarse = fine.coarsened(config.coarse_factor)
    guess = se2.compose(truth, OFF_LATTICE * 0.5)
    window = search_window(query, guess, config)
    scores = search(fine, coarse, query, guess, window, exhaustive=True)
    f = config.coarse_factor
    for i0 in range(0, scores.shape[1], f):
        for j0 in range(0, scores.shape[2], f):
            block = window.poses(guess)[:, i0, j0]
            bound = coarse.score(block, query)
            assert np.all(bound >= scores[:, i0:i0 + f, j0:j0 + f].max(axis=(1, 2)) - 1e-12)


# --- branch and bound -------------------------------------------------------------------

@pytest.mark.parametrize("a,factor", [(10, 3), (150, 4), (300, 6), (450, 2)])
def test_branch_and_bound_finds_the_brute_force_optimum(a, factor):
    ref, query, truth = _pair("office-loop", a)
    config = ScanMatchConfig(window_xy=0.2, window_theta=0.08, coarse_factor=factor, icp="none")
    guess = se2.compose(truth, OFF_LATTICE * 0.5)
    fine = LikelihoodGrid.from_points(ref, config.resolution, config.sigma)
    coarse = fine.coarsened(factor)
    result = correlative_match(fine, coarse, query, guess, config)
    query = query[np.hypot(query[:, 0], query[:, 1]) <= config.max_range]
    candidates = search_window(query, guess, config).poses(guess).reshape(-1, 3)
    brute = fine.score(candidates, query)
    best = candidates[int(np.argmax(brute))]
    assert result.score == pytest.approx(brute.max(), abs=1e-12)
    assert np.allclose(result.pose[:2], best[:2], atol=1e-9)
    assert float(se2.wrap_angle(result.pose[2] - best[2])) == pytest.approx(0.0, abs=1e-9)
    evaluated = search(fine, coarse, query, guess, search_window(query, guess, config))
    assert 0 < np.count_nonzero(evaluated >= 0) < evaluated.size  # it did prune


# --- ICP --------------------------------------------------------------------------------

@pytest.mark.parametrize("a", [0, 180, 400])
def test_icp_alone_converges_from_a_small_offset(a):
    ref, query, truth = _pair("office-loop", a)
    start = se2.compose(truth, np.array([0.06, -0.04, 0.03]))
    result = icp_refine(ref, query, start)
    metres, degrees = _error(truth, result.pose)
    assert result.ok and 1 < result.iterations <= 30
    assert metres < 0.01 and degrees < 0.15
    assert _error(truth, start)[0] > 0.07


@pytest.mark.parametrize("a", [0, 180, 400])
def test_open3d_icp_agrees_with_point_to_line(a):
    pytest.importorskip("open3d")
    ref, query, truth = _pair("office-loop", a)
    start = se2.compose(truth, np.array([0.06, -0.04, 0.03]))
    ours = icp_refine(ref, query, start)
    theirs = icp_refine(ref, query, start, ScanMatchConfig(icp="open3d"))
    metres, degrees = _error(ours.pose, theirs.pose)
    assert theirs.ok and theirs.iterations > 1
    assert metres < 0.01 and degrees < 0.1


@pytest.mark.parametrize("a", [0, 180, 400])
def test_point_to_point_icp_converges_from_a_small_offset(a):
    ref, query, truth = _pair("office-loop", a)
    start = se2.compose(truth, np.array([0.06, -0.04, 0.03]))
    result = icp_refine(ref, query, start, ScanMatchConfig(icp="point_to_point"))
    metres, degrees = _error(truth, result.pose)
    # Measured on these pairs: at most 0.6 cm and 0.22 degrees (point-to-line: 0.3 cm and
    # 0.1 degrees); other pairs reach 2 cm and 0.9 degrees, as pairing samples rather than
    # surfaces does.
    assert result.ok and result.iterations > 1
    assert metres < 0.01 and degrees < 0.3
    assert np.all(np.linalg.eigvalsh(result.covariance) > 0.0)


@settings(max_examples=50, deadline=None)
@given(st.floats(-2, 2), st.floats(-2, 2), st.floats(-3.1, 3.1), st.integers(0, 10**6))
def test_rigid_fit_recovers_a_known_motion_and_ignores_zero_weights(x, y, theta, seed):
    rng = np.random.default_rng(seed)
    source = rng.uniform(-5, 5, size=(40, 2))
    motion = np.array([x, y, theta])
    target = se2.transform_points(motion, source)
    weights = rng.uniform(0.1, 1.0, size=40)
    target[:5] += rng.uniform(1, 3, size=(5, 2))  # outliers, given no weight
    weights[:5] = 0.0
    fit = rigid_fit(source, target, weights)
    assert np.allclose(fit[:2], motion[:2], atol=1e-9)
    assert float(se2.wrap_angle(fit[2] - theta)) == pytest.approx(0.0, abs=1e-9)


def _fake_refine(monkeypatch, pose_of):
    """Make the matcher's ICP step return ``pose_of(start)``, claiming a perfect score."""
    def fake(lines, q, start, config):
        return MatchResult(pose_of(start), np.eye(3), 1.0, True, 7)

    monkeypatch.setattr(matcher_module, "refine", fake)


def test_an_icp_result_that_scores_worse_is_dropped(monkeypatch):
    ref, query, truth = _pair("office-loop", 240)
    guess = se2.compose(truth, PERTURBATION)
    correlative = match_scans(ref, query, guess, ScanMatchConfig(icp="none"))
    _fake_refine(monkeypatch, lambda start: se2.compose(start, np.array([0.0, 0.0, 0.2])))
    result = match_scans(ref, query, guess)
    assert matcher_module.in_window(se2.compose(correlative.pose, [0, 0, 0.2]), guess,
                                    ScanMatchConfig())
    assert np.array_equal(result.pose, correlative.pose) and result.iterations == 0


def test_an_icp_result_outside_the_search_window_is_dropped(monkeypatch):
    ref, query, truth = _pair("office-loop", 240)
    config = ScanMatchConfig(window_xy=0.05)
    guess = se2.compose(truth, np.array([0.2, 0.0, 0.0]))
    correlative = match_scans(ref, query, guess, config.model_copy(update={"icp": "none"}))
    _fake_refine(monkeypatch, lambda start: truth)
    hits = query[np.hypot(query[:, 0], query[:, 1]) <= config.max_range]
    assert ScanMatcher(ref, config).grid_fine.score(truth, hits)[0] > correlative.score
    result = match_scans(ref, query, guess, config)
    assert np.array_equal(result.pose, correlative.pose) and result.iterations == 0


# --- covariance -------------------------------------------------------------------------

def _along_across(world: str, a: int) -> tuple[float, float, np.ndarray]:
    """Variance of the match along and across the robot's heading, and the covariance."""
    ref, query, truth = _pair(world, a, gap=2)
    result = match_scans(ref, query, se2.compose(truth, np.array([0.05, -0.04, 0.03])))
    heading = _log(world).reference.poses[a, 2]
    along = np.array([np.cos(heading), np.sin(heading), 0.0])
    across = np.array([-np.sin(heading), np.cos(heading), 0.0])
    return along @ result.covariance @ along, across @ result.covariance @ across, result.covariance


def test_covariance_is_symmetric_positive_definite():
    for world, a in [("office-loop", 0), ("office-loop", 300), ("long-corridor", 100)]:
        cov = _along_across(world, a)[2]
        assert np.array_equal(cov, cov.T) and np.all(np.linalg.eigvalsh(cov) > 0.0)
    ref, query, truth = _pair("office-loop", 300)
    icp_cov = icp_refine(ref, query, truth).covariance
    assert np.allclose(icp_cov, icp_cov.T) and np.all(np.linalg.eigvalsh(icp_cov) > 0.0)


def test_covariance_is_tight_where_the_scene_constrains_the_match():
    for a in (0, 100, 300):
        _, _, cov = _along_across("office-loop", a)
        assert np.sqrt(np.linalg.eigvalsh(cov[:2, :2]).max()) < 0.03  # m
        assert np.sqrt(cov[2, 2]) < 0.01  # rad
        assert np.sqrt(np.linalg.eigvalsh(cov[:2, :2]).min()) >= 0.05 / np.sqrt(12)  # the floor


def test_covariance_is_larger_along_a_corridor_than_across_it():
    # The first leg of long-corridor runs along +x; steps 20 .. 180 are well inside it.
    pairs = np.array([_along_across("long-corridor", a)[:2] for a in range(20, 200, 20)])
    along, across = pairs.mean(axis=0)
    assert along > 2.0 * across
    assert np.all(pairs[:, 0] >= 0.95 * pairs[:, 1])


# --- degenerate input and config --------------------------------------------------------

@pytest.mark.parametrize("matcher", ["match_scans", "icp_refine", "point_to_point", "none"])
def test_too_few_points_is_not_ok_and_keeps_the_guess(matcher):
    ref, query, truth = _pair("office-loop", 0)
    guess = se2.compose(truth, PERTURBATION)
    config = ScanMatchConfig(icp=matcher if matcher in ("none", "point_to_point")
                             else "point_to_line")
    run = icp_refine if matcher in ("icp_refine", "point_to_point") else match_scans
    for r, q in [(ref, query[:10]), (ref[:10], query), (ref, np.zeros((0, 2))),
                 (np.zeros((0, 2)), query)]:
        result = run(r, q, guess, config)
        assert result.ok is False and np.array_equal(result.pose, guess)
        assert np.all(np.linalg.eigvalsh(result.covariance) > 0.0)


def test_query_hits_beyond_max_range_are_ignored():
    ref, query, truth = _pair("office-loop", 0)
    near = np.hypot(query[:, 0], query[:, 1]) <= 4.0
    config = ScanMatchConfig(max_range=4.0, min_points=int(near.sum()) + 1)
    assert match_scans(ref, query, truth, config).ok is False
    assert match_scans(ref, query, truth, config.model_copy(update={"min_points": 20})).ok


def test_matching_is_deterministic():
    ref, query, truth = _pair("office-loop", 120)
    guess = se2.compose(truth, OFF_LATTICE)
    a, b = match_scans(ref, query, guess), match_scans(ref, query, guess)
    assert np.array_equal(a.pose, b.pose) and np.array_equal(a.covariance, b.covariance)
    assert a.score == b.score and a.iterations == b.iterations


def test_config_rejects_unknown_fields_and_bad_values():
    with pytest.raises(ValidationError):
        ScanMatchConfig(resolutoin=0.1)
    with pytest.raises(ValidationError):
        ScanMatchConfig(resolution=-0.05)
    with pytest.raises(ValidationError):
        ScanMatchConfig(icp="point_to_plane")
    assert all(f.description for f in ScanMatchConfig.model_fields.values())


# --- benchmark --------------------------------------------------------------------------

def test_missing_log_is_a_clear_error(tmp_path, monkeypatch):
    monkeypatch.setenv("SLAMKIT_DATA", str(tmp_path))
    with pytest.raises(DatasetNotFoundError, match="intel"):
        bench_scanmatch(n_pairs=2)


def test_small_benchmark_run(shared_data):
    out = bench_scanmatch(n_pairs=8)
    assert out["pairs"] == 8 and out["fraction_ok"] == 1.0
    assert out["matches_per_s"] == pytest.approx(1e3 / out["ms_per_match"])
    assert out["correlative_matches_per_s"] > 0 and 0.3 < out["median_score"] <= 1.0
    assert out["median_error_m"] < out["odometry_median_error_m"]


@pytest.mark.parametrize("icp", ["point_to_line", "point_to_point"])
def test_icp_needs_min_points_pairs_not_residuals(icp):
    # 30 query hits on the reference's walls, 30 in its free space near the robot: 60 hits
    # but 30 pairs. Point-to-point has two residuals per pair; the pairs must count.
    ref, query, truth = _pair("office-loop", 0)
    free = np.column_stack([np.linspace(0.1, 0.3, 30), np.zeros(30)])
    near = np.hypot(*(se2.transform_points(truth, free)[:, None] - ref[None]).transpose(2, 0, 1))
    assert near.min() > ScanMatchConfig().icp_max_distance
    both = np.vstack([query[:30], free])
    assert icp_refine(ref, both, truth, ScanMatchConfig(icp=icp, min_points=25)).ok
    assert not icp_refine(ref, both, truth, ScanMatchConfig(icp=icp, min_points=40)).ok
