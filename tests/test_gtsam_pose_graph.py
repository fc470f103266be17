"""The gtsam-pose-graph backend: loop closing on a simulated loop with drift, a false loop
under the robust kernel and without, LM vs iSAM2, the output frame, repeatability, config
rules, the missing-gtsam error, and the front end's building blocks."""

from __future__ import annotations

import json
import sys

import numpy as np
import pytest
from pydantic import ValidationError

import backends.gtsam_pose_graph  # noqa: F401  (registers "gtsam-pose-graph")
from backends.gtsam_pose_graph import (
    GtsamPoseGraphBackend, GtsamPoseGraphConfig, frontend, matching, refine)
from backends.gtsam_pose_graph.graph import GrowingGraph
from backends.gtsam_pose_graph.optimizer import graph_error
from evaluation.ate import ate
from toolkit import se2
from toolkit.errors import ConfigError, MissingDependencyError, NotApplicableError
from toolkit.registry import get_backend, make_backend
from toolkit.scanmatch import MatchResult
from toolkit.sim import SimulationConfig, simulate
from toolkit.types import Log, Scans, Trajectory

pytest.importorskip("gtsam")

#: A false loop: key node 20 (x 7.4, y -3.0) "is" key node 200 (x 8.2, y 12.0), 15 m away.
FALSE_LOOP = (20, 200, np.zeros(3), None)


@pytest.fixture(scope="module")
def loop() -> Log:
    """The office loop with strong wheel drift (dead reckoning ATE about 3.9 m)."""
    return simulate("office-loop", seed=0,
                    config=SimulationConfig(wheel_noise=0.01, heading_bias=-0.005))


def _run(log: Log, injected=(), **params):
    backend = GtsamPoseGraphBackend(GtsamPoseGraphConfig(**params), injected_loops=injected)
    return backend.run(log, np.random.default_rng(0))


@pytest.fixture(scope="module")
def lm(loop):
    return _run(loop)


@pytest.fixture(scope="module")
def isam2(loop):
    return _run(loop, optimizer="isam2")


def _ate(log: Log, estimate) -> float:
    trajectory = estimate if isinstance(estimate, Trajectory) else estimate.trajectory
    return ate(log.reference, trajectory).rmse


def test_registered_with_its_needs():
    cls = get_backend("gtsam-pose-graph")
    assert cls is GtsamPoseGraphBackend and cls.Config is GtsamPoseGraphConfig
    assert cls.needs == {"odometry", "scans"}
    backend = make_backend("gtsam-pose-graph", {"optimizer": "isam2",
                                                "loop_matcher": {"window_xy": 0.3}})
    assert backend.config.optimizer == "isam2" and backend.config.loop_matcher.window_xy == 0.3


def test_robust_is_gnc_under_lm_and_cauchy_under_isam2_unless_set():
    assert GtsamPoseGraphConfig().robust == "gnc"
    assert GtsamPoseGraphConfig(optimizer="isam2").robust == "cauchy"
    assert GtsamPoseGraphConfig(optimizer="isam2", robust="huber").robust == "huber"
    assert GtsamPoseGraphConfig(robust="cauchy").robust == "cauchy"
    with pytest.raises(ConfigError, match="robust: gnc needs optimizer: lm"):
        make_backend("gtsam-pose-graph", {"optimizer": "isam2", "robust": "gnc"})
    with pytest.raises(ConfigError, match="suspect_robust_k needs robust: gnc"):
        make_backend("gtsam-pose-graph", {"robust": "cauchy", "suspect_robust_k": 1.0})


def test_closes_the_loop_and_beats_dead_reckoning(loop, lm):
    dead_reckoning = _ate(loop, loop.dead_reckoning())
    without_loops = _ate(loop, _run(loop, loop_candidates=0))
    d = lm.diagnostics
    assert dead_reckoning > 3.0
    assert d["loops_accepted"] >= 10 and d["loops_proposed"] >= d["loops_accepted"]
    # Measured (seed 0's lattice, session 20): dead reckoning 3.9 m; 0.017 m with loops,
    # 0.058 m from the scan-matched odometry edges alone (loop_candidates=0).
    assert _ate(loop, lm) < 0.025 < 0.01 * dead_reckoning
    assert without_loops > 1.4 * _ate(loop, lm)  # measured 3.4


def test_a_false_loop_is_dropped_by_gnc_and_wrecks_the_graph_without_it(loop, lm):
    clean = _ate(loop, lm)
    robust = _run(loop, injected=[FALSE_LOOP])
    plain = _run(loop, injected=[FALSE_LOOP], robust="none")
    assert robust.diagnostics["loops_injected"] == plain.diagnostics["loops_injected"] == 1
    assert robust.diagnostics["loops_rejected"] == [[20, 200]]
    assert lm.diagnostics["loops_rejected"] == plain.diagnostics["loops_rejected"] == []
    # Measured (session 20): GNC 0.016 m (clean: 0.017 m); no kernel 8.6 m, Huber 8.6 m,
    # Cauchy 0.51 m: its pull on a 750-sigma outlier bends the chain of 0.1 m fields.
    assert _ate(loop, robust) < clean + 0.01
    assert _ate(loop, plain) > 1.0


def _nearly_right_loop(log: Log, i: int, j: int, offset: float):
    """Key node ``j`` in the frame of key node ``i`` from the reference, moved ``offset`` m
    along x: a false loop that the chain can bend to."""
    keys = frontend.select_key_scans(log.odometry, 0.3, 0.3)
    truth = se2.between(log.reference.poses[keys[i]], log.reference.poses[keys[j]])
    return (i, j, se2.compose(truth, np.array([offset, 0.0, 0.0])), None)


def test_suspect_threshold_drops_a_nearly_right_false_loop_that_gnc_keeps(loop, lm):
    false = [_nearly_right_loop(loop, 20, 200, 1.0)]
    kept = _run(loop, injected=false)
    dropped = _run(loop, injected=false, suspect_robust_k=1.0)
    # Measured (session 22, seed 0's lattice): GNC alone keeps it, 0.188 m; with the first
    # pass at 1 sigma it is left out, 0.0169 m (clean: 0.0173 m).
    assert kept.diagnostics["loops_rejected"] == [] and _ate(loop, kept) > 0.1
    assert dropped.diagnostics["loops_suspended"] == [[20, 200]]
    assert dropped.diagnostics["loops_rejected"] == [[20, 200]]
    assert _ate(loop, dropped) < _ate(loop, lm) + 0.005
    assert lm.diagnostics["loops_suspended"] == []


def _straight_chain(config: GtsamPoseGraphConfig, nodes: int):
    """A GrowingGraph of ``nodes`` key nodes 0.3 m apart along x, tied by exact odometry."""
    graph, step = GrowingGraph(config, np.zeros(3), nodes), np.array([0.3, 0.0, 0.0])
    for n in range(1, nodes):
        graph.add_node(se2.compose(graph.poses[n - 1], step))
        graph.add_edge(n - 1, n, step, np.diag([1e4, 1e4, 1e5]), "odometry")
    return graph


def test_the_graph_errors_leave_out_the_suspended_loop():
    config = GtsamPoseGraphConfig(suspect_robust_k=1.0, optimize_every=0)
    graph = _straight_chain(config, 30)
    graph.add_edge(0, 25, np.array([8.5, 0.0, 0.0]), np.diag([1e4, 1e4, 1e5]), "loop")
    figures = graph.finish()  # the loop is 1 m off and has no neighbour: left out
    assert figures["loops_suspended"] == [[0, 25]]
    chain_alone = graph_error(_straight_chain(config, 30).problem(), "gnc")
    assert figures["initial_error"] == pytest.approx(chain_alone, abs=1e-9)
    assert figures["final_error"] <= figures["initial_error"] + 1e-9


def test_loops_support_each_other_when_their_cycle_closes():
    poses = np.column_stack([np.arange(60) * 0.3, np.zeros(60), np.zeros(60)])
    edges = np.array([[0, 1], [0, 40], [2, 42], [1, 41], [10, 30], [20, 50]])
    measurements = se2.between(poses[edges[:, 0]], poses[edges[:, 1]])
    measurements[3, 1] += 0.5  # (1, 41): its neighbours agree with each other, not with it
    is_loop = np.array([False, True, True, True, True, True])
    found = frontend.supported_loops(edges, measurements, is_loop, poses, 5, 0.1, 0.03)
    # (20, 50) has no neighbour; (10, 30) none either; the odometry edge is never a loop.
    assert found.tolist() == [False, True, True, False, False, False]
    assert not frontend.supported_loops(edges, measurements, is_loop, poses, 1, 0.1, 0.03)[1]
    judged = frontend.supported_loops(edges, measurements, is_loop, poses, 5, 0.1, 0.03,
                                      judged=np.array([1, 3]))
    assert judged.tolist() == [False, True, False, False, False, False]  # (2, 42) not judged


def test_isam2_and_lm_agree(loop, lm, isam2):
    assert isam2.diagnostics["optimizations"] == isam2.diagnostics["key_nodes"] - 1
    assert _ate(loop, isam2) < 0.025  # measured 0.014 m (Cauchy: iSAM2 takes no GNC)
    gap = np.hypot(*(lm.trajectory.xy - isam2.trajectory.xy).T)
    assert np.median(gap) < 0.03 and gap.max() < 0.06  # measured 0.010 and 0.034 m


def test_output_frame_stamps_and_repeatability(loop, lm):
    np.testing.assert_array_equal(lm.trajectory.stamps, loop.stamps)
    np.testing.assert_allclose(lm.trajectory.poses[0], loop.initial_pose, atol=1e-9)
    again = _run(loop)
    np.testing.assert_array_equal(again.trajectory.poses, lm.trajectory.poses)
    assert again.diagnostics["loops"] == lm.diagnostics["loops"]


def test_the_seed_draws_the_submap_lattice_unless_it_is_fixed(loop):
    head = loop.head(120)
    runs = {(lattice, seed): GtsamPoseGraphBackend(GtsamPoseGraphConfig(
        submap_lattice=lattice)).run(head, np.random.default_rng(seed))
        for lattice in ("seeded", "fixed") for seed in (0, 1)}
    offsets = {key: run.diagnostics["submap_lattice"] for key, run in runs.items()}
    assert offsets[("fixed", 0)] == offsets[("fixed", 1)] == [0.0, 0.0]
    assert offsets[("seeded", 0)] != offsets[("seeded", 1)]
    assert all(0.0 <= f < 1.0 for f in offsets[("seeded", 0)] + offsets[("seeded", 1)])
    np.testing.assert_array_equal(runs[("fixed", 0)].trajectory.poses,
                                  runs[("fixed", 1)].trajectory.poses)
    assert not np.array_equal(runs[("seeded", 0)].trajectory.poses,
                              runs[("seeded", 1)].trajectory.poses)


def test_diagnostics_are_serialisable(lm):
    d = json.loads(json.dumps(lm.diagnostics))
    for key in ("loops_proposed", "loops_accepted", "iterations", "final_error", "key_nodes",
                "seconds", "loops"):
        assert key in d, key
    assert len(d["loops"]) == d["loops_accepted"]
    assert all(i < j and 0 < score <= 1 for i, j, score in d["loops"])
    assert d["key_nodes"] == len(d["key_steps"]) and d["key_steps"][0] == 0
    assert d["final_error"] < d["initial_error"]
    assert d["config"]["robust"] == "gnc" and d["iterations"] >= 1  # GNC's LM solves


def test_config_rejects_unknown_fields():
    with pytest.raises(ValidationError):
        GtsamPoseGraphConfig(loop_raduis=3.0)
    with pytest.raises(ValidationError):
        GtsamPoseGraphConfig(odometry_matcher={"window": 0.5})
    with pytest.raises(ValidationError):
        GtsamPoseGraphConfig(optimizer="gauss-newton")


def test_missing_gtsam_names_what_to_install(loop, monkeypatch):
    monkeypatch.setitem(sys.modules, "gtsam", None)  # makes `import gtsam` fail
    with pytest.raises(MissingDependencyError, match="pip install gtsam"):
        GtsamPoseGraphBackend().run(loop.head(20), np.random.default_rng(0))


def test_needs_scans(loop):
    log = Log(loop.stamps, loop.odometry, loop.metadata)
    with pytest.raises(NotApplicableError):
        GtsamPoseGraphBackend().run(log, np.random.default_rng(0))


# --- front end ---------------------------------------------------------------------------


def test_key_scans_every_distance_or_turn():
    odometry = np.array([[0.25, 0, 0]] * 8 + [[0.0, 0, 0.125]] * 4 + [[0.1, 0, -0.1]])
    keys = frontend.select_key_scans(odometry, distance=0.5, rotation=0.25)
    assert keys.tolist() == [0, 2, 4, 6, 8, 10, 12]


def test_interpolation_keeps_key_poses_and_adds_odometry():
    odometry = np.array([[1.0, 0.0, 0.1]] * 6)
    keys = np.array([0, 3])
    key_poses = np.array([[5.0, 5.0, 0.0], [0.0, 0.0, 1.0]])
    poses = frontend.interpolate_trajectory(odometry, keys, key_poses)
    np.testing.assert_allclose(poses[keys], key_poses, atol=1e-12)
    np.testing.assert_allclose(poses[:3], se2.chain(key_poses[0], odometry[:2]), atol=1e-12)
    np.testing.assert_allclose(poses[3:], se2.chain(key_poses[1], odometry[3:]), atol=1e-12)
    blended = frontend.interpolate_trajectory(odometry, keys, key_poses, blend=True)
    np.testing.assert_allclose(blended[keys], key_poses, atol=1e-12)
    np.testing.assert_allclose(blended[3:], poses[3:], atol=1e-12)  # after the last key
    # Between the keys the mismatch at key 3 is spread: step 2 lies 2/3 of the way to it.
    gap = np.hypot(*(poses[:3, :2] - se2.chain(key_poses[0], odometry[:2])[:, :2]).T)
    assert gap.max() < 1e-12
    assert np.hypot(*(blended[2, :2] - key_poses[1, :2])) < np.hypot(*(poses[2, :2]
                                                                         - key_poses[1, :2]))


def test_refinement_pulls_scans_between_keys_onto_the_key_map(loop):
    keys = frontend.select_key_scans(loop.odometry, distance=0.3, rotation=0.3)
    truth = loop.reference.poses
    rng = np.random.default_rng(1)
    noisy = truth + rng.normal(0.0, [0.04, 0.04, 0.02], truth.shape)
    noisy[keys] = truth[keys]
    points = frontend.key_scan_points(loop.scans, keys)
    config = GtsamPoseGraphConfig().refine_matcher
    refined, count = refine.refine_between_keys(loop.scans, keys, points, truth[keys], noisy,
                                                config)
    inner = np.setdiff1d(np.arange(len(truth)), keys)
    assert count > 0.9 * len(inner)
    np.testing.assert_array_equal(refined[keys], truth[keys])
    before = np.hypot(*(noisy[inner, :2] - truth[inner, :2]).T)
    after = np.hypot(*(refined[inner, :2] - truth[inner, :2]).T)
    assert np.median(after) < 0.25 * np.median(before)


def test_refinement_retries_scans_whose_interpolated_pose_is_far_off(loop):
    # Odometry wrong between keys (freiburg-079 backing up): 0.35 m off, beyond the 0.15 m
    # window. Only the retries from the scan before and from the key-to-key line find them.
    keys = frontend.select_key_scans(loop.odometry, distance=0.3, rotation=0.3)
    truth = loop.reference.poses
    wrong = truth.copy()
    inner = np.setdiff1d(np.arange(len(truth)), keys)
    wrong[inner] = se2.compose(truth[inner], np.array([0.35, 0.0, 0.0]))
    points = frontend.key_scan_points(loop.scans, keys)
    config = GtsamPoseGraphConfig().refine_matcher
    plain, _ = refine.refine_between_keys(loop.scans, keys, points, truth[keys], wrong, config)
    retried, count = refine.refine_between_keys(loop.scans, keys, points, truth[keys], wrong,
                                                config, retry_score=0.75)
    assert count > 0.9 * len(inner)
    off_plain = np.hypot(*(plain[inner, :2] - truth[inner, :2]).T)
    off_retried = np.hypot(*(retried[inner, :2] - truth[inner, :2]).T)
    assert np.median(off_plain) > 0.3 and np.median(off_retried) < 0.03
    assert GtsamPoseGraphConfig().refine_retry_score == 0.75
    assert GtsamPoseGraphConfig(refine_retry_score=None).refine_retry_score is None
    with pytest.raises(ValidationError):
        GtsamPoseGraphConfig(refine_retry_score=1.5)


def test_refinement_finds_a_turn_the_wheels_missed_between_keys(loop):
    # freiburg-079, scans 800-810: the robot turns 18.5 degrees between two keys and the
    # wheels do not see it. The refine window must cover that from the interpolated pose.
    keys = frontend.select_key_scans(loop.odometry, distance=0.3, rotation=0.3)
    truth = loop.reference.poses
    missed = truth.copy()
    inner = np.setdiff1d(np.arange(len(truth)), keys)
    missed[inner] = se2.compose(truth[inner], np.array([0.0, 0.0, -0.25]))
    points = frontend.key_scan_points(loop.scans, keys)
    config = GtsamPoseGraphConfig().refine_matcher
    refined, count = refine.refine_between_keys(loop.scans, keys, points, truth[keys], missed,
                                                config)
    assert count > 0.9 * len(inner)
    heading = np.abs(se2.wrap_angle(refined[inner, 2] - truth[inner, 2]))
    assert np.degrees(np.median(heading)) < 0.5


def test_wheel_scale_is_learned_from_the_matches():
    # Wheels 5 % short: the matched travel is 1 / 0.95 of the wheel travel.
    short = simulate("office-loop", seed=0, config=SimulationConfig(
        wheel_scale_error_left=-0.05, wheel_scale_error_right=-0.05)).head(200)
    calibrated, raw = _run(short), _run(short, wheel_scale_window=0)
    assert calibrated.diagnostics["wheel_scale"] == pytest.approx(1 / 0.95, abs=0.01)
    assert raw.diagnostics["wheel_scale"] == 1.0
    # The scaled wheel edges are used: 0.007 m against 0.057 m with the raw ones.
    assert (ate(short.reference, calibrated.trajectory).rmse
            < 0.5 * ate(short.reference, raw.trajectory).rmse)


def test_backing_up_is_matched_from_the_previous_step_not_the_wheels(loop):
    # Scan 1 seen from scan 2 of the office loop: the robot backs up 0.275 m while the
    # wheel odometry counts 0.275 m forward (freiburg-079), 0.55 m off, outside the window.
    ref = loop.reference.poses
    truth = se2.between(ref[2], ref[1])
    reference, query = loop.scans.points(2), loop.scans.points(1)
    wheel, previous = np.array([-truth[0], 0.0, 0.0]), truth + [0.02, -0.01, 0.005]
    for velocity_start in (True, False):
        backend = GtsamPoseGraphBackend(GtsamPoseGraphConfig(
            odometry_velocity_start=velocity_start))
        backend._start(loop, np.random.default_rng(0))
        match, _ = backend._consecutive_match(reference, query, wheel, previous)
        np.testing.assert_allclose(match.pose, truth, atol=0.015)
        diag = backend._diag
        # From the previous step the match needs no wide retry; from the wheels alone it does.
        assert (diag["odometry_velocity_starts"], diag["odometry_retries"]) == (
            (1, 0) if velocity_start else (0, 1))


def test_another_optimum_must_score_clearly_higher_to_replace_a_match():
    backend = GtsamPoseGraphBackend()  # odometry_start_margin 0.1, window 0.4 m / 0.35 rad
    wheel = np.array([1.0, 0.0, 0.0])

    def match(x: float, score: float, ok: bool = True):
        return MatchResult(np.array([x, 0.0, 0.0]), np.eye(3), score, ok)

    replaces = backend._replaces
    assert replaces(match(0.0, 0.30), match(1.0, 0.5, ok=False), wheel, wheel)
    assert not replaces(match(0.0, 0.9, ok=False), match(1.0, 0.5), wheel, wheel)
    # The same optimum (within 5 cm) keeps the current match, whatever it scores.
    assert not replaces(match(1.04, 0.9), match(1.0, 0.5), wheel, wheel)
    # Another optimum 1.1 m away along a corridor, 0.07 higher (fhw step 110): refused.
    assert not replaces(match(-0.1, 0.41), match(1.0, 0.34), wheel, wheel)
    # 0.23 higher (freiburg-079 backing up): taken.
    assert replaces(match(-0.35, 0.76), match(0.2, 0.53), wheel, wheel)
    # A current match on its window's edge (0.35 m from its start) needs no margin...
    assert replaces(match(0.9, 0.41), match(0.65, 0.40), wheel, wheel)
    # ... but still the higher log-posterior.
    assert not replaces(match(-0.1, 0.34), match(0.65, 0.41), wheel, wheel)


def test_loop_candidates_respect_gap_radius_and_spacing():
    poses = np.zeros((40, 3))
    poses[:, 0] = np.r_[np.arange(20) * 0.5, 9.5 - np.arange(20) * 0.5]  # there and back
    picked = frontend.loop_candidates(poses, 39, radius=1.6, min_gap=10, count=2, spacing=2)
    assert picked.tolist() == [0, 3]  # nearest first, then one more than 2 nodes away
    assert frontend.loop_candidates(poses, 39, 1.2, 10, 2, 2).tolist() == [0]
    assert frontend.loop_candidates(poses, 39, 1.6, 10, 0, 2).size == 0
    assert frontend.loop_candidates(poses, 12, 10.0, 20, 2, 2).size == 0


def test_voxel_downsample_and_submap():
    pts = np.array([[0.01, 0.01], [0.03, 0.02], [1.0, 1.0]])
    np.testing.assert_allclose(frontend.voxel_downsample(pts, 0.05), [[0.02, 0.015], [1.0, 1.0]])
    # Shifted by 0.6 of a cell in x, the lattice puts a boundary at x = 0.02 between the two.
    shifted = frontend.voxel_downsample(pts, 0.05, np.array([0.6, 0.0]))
    np.testing.assert_allclose(shifted, [[0.01, 0.01], [0.03, 0.02], [1.0, 1.0]])
    points = [np.array([[1.0, 0.0]]), np.array([[1.0, 0.0]])]
    poses = np.array([[0.0, 0.0, 0.0], [1.0, 0.0, np.pi / 2]])
    sub = frontend.submap(points, poses, np.array([0, 1]), poses[0], 0.05)
    np.testing.assert_allclose(sub, [[1.0, 0.0], [1.0, 1.0]], atol=1e-12)


def test_voxel_downsample_is_the_mean_per_cell_in_cell_order():
    rng = np.random.default_rng(3)
    pts = rng.uniform([-3.0, -0.4], [2.0, 5.0], size=(2000, 2))
    lattice = np.array([0.3, 0.8])
    cells = {}
    for p, c in zip(pts, np.floor(pts / 0.25 + lattice).astype(int)):
        cells.setdefault(tuple(c), []).append(p)
    expected = [np.mean(cells[c], axis=0) for c in sorted(cells)]
    np.testing.assert_allclose(frontend.voxel_downsample(pts, 0.25, lattice), expected,
                               rtol=0, atol=1e-12)


def test_score_covariance_is_wide_along_a_flat_direction():
    offsets = matching.covariance_lattice(0.4, 0.05, 0.06, 13)
    # A "corridor" along x: the score falls off across it (y) and in theta, not along it.
    scores = np.exp(-(offsets[:, 1] / 0.05) ** 2 - (offsets[:, 2] / 0.01) ** 2)
    cov = matching.score_covariance(scores, offsets, points=30.0)
    assert np.sqrt(cov[0, 0]) > 0.2 and np.sqrt(cov[1, 1]) < 0.02
    info = matching.match_information(cov, 0.02, 0.005)
    assert np.all(np.linalg.eigvalsh(info) > 0)


def test_free_space_violation_flags_a_shifted_wall():
    angles = np.linspace(-np.pi / 2, np.pi / 2, 181)
    ranges = np.minimum(2.0 / np.maximum(np.cos(angles), 1e-9), 20.0)  # a wall at x = 2 m
    scans = Scans(ranges[None], angles, 20.0)
    hits = scans.points(0)
    poses = np.zeros((1, 3))
    assert matching.free_space_violation(scans, poses, hits, np.zeros(3), 0.1, 10.0) < 0.05
    shifted = np.array([-1.0, 0.0, 0.0])  # puts the query's wall at x = 1 m, in free space
    assert matching.free_space_violation(scans, poses, hits, shifted, 0.1, 10.0) > 0.5


def test_the_estimate_carries_its_optimised_graph_keyed_by_log_step(lm, loop):
    graph, diag = lm.pose_graph, lm.diagnostics
    assert graph.ids.tolist() == diag["key_steps"]
    np.testing.assert_allclose(graph.poses, lm.trajectory.poses[graph.ids], atol=1e-9)
    assert len(graph.edges) >= len(graph.ids) - 1 + diag["loops_accepted"]
    assert set(graph.edges.ravel()) <= set(graph.ids)
    consecutive = graph.edges[:, 1] == np.roll(graph.ids, -1)[np.searchsorted(graph.ids,
                                                                              graph.edges[:, 0])]
    assert (~consecutive).sum() >= diag["loops_accepted"] > 0  # the loop closures are there
