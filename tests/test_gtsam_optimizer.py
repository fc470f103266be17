"""The gtsam pose-graph optimiser: gtsam's own figures on w100/w10000, LM vs iSAM2, robust
kernels, the online iSAM2 wrapper, and a clear error without gtsam."""

from __future__ import annotations

import sys

import numpy as np
import pytest

from backends.gtsam_pose_graph.incremental import IncrementalGraph
from backends.gtsam_pose_graph.optimizer import (
    GraphProblem, build_factor_graph, from_pose_graph, gnc_solves, graph_error, optimize,
)
from toolkit import se2
from toolkit.errors import MissingDependencyError
from toolkit.types import PoseGraph

gtsam = pytest.importorskip("gtsam")

#: gtsam.load2D + Levenberg–Marquardt (default params), gtsam 4.3: initial and final error.
GTSAM_FIGURES = {"w100": (38.544575, 0.5689274), "w10000": (2.7603148e7, 144.86738)}

ODOMETRY_INFORMATION = np.diag([1 / 0.05**2, 1 / 0.02**2, 1 / 0.01**2])
LOOP_INFORMATION = np.diag([1 / 0.01**2, 1 / 0.01**2, 1 / 0.005**2])


def _read(name: str) -> PoseGraph:
    from toolkit.io import read_pose_graph

    return read_pose_graph(gtsam.findExampleDataFile(f"{name}.graph"))


@pytest.mark.parametrize("name", ["w100", "w10000"])
def test_manhattan_graphs_reproduce_gtsam(name):
    graph = _read(name)
    assert len(graph.equivalences) > 0  # the TORO EQUIV lines are read (and ignored, as load2D)
    result = optimize(from_pose_graph(graph), method="lm")
    initial, final = GTSAM_FIGURES[name]
    assert result.initial_error == pytest.approx(initial, rel=1e-3)
    assert result.final_error == pytest.approx(final, rel=1e-3)
    assert result.poses.shape == (len(graph.ids), 3)
    assert np.all(np.abs(result.poses[:, 2]) <= np.pi)


def test_our_graph_matches_load2d_factor_for_factor():
    graph, values = build_factor_graph(from_pose_graph(_read("w100"), prior=False))
    theirs, their_values = gtsam.load2D(gtsam.findExampleDataFile("w100.graph"))
    assert graph.size() == theirs.size() and values.size() == their_values.size()
    # same error at a perturbed point too: same measurements, information order and keys
    # (ours are X(id), theirs plain ids, so compare pose by pose)
    rng = np.random.default_rng(3)
    ours_at, theirs_at = gtsam.Values(), gtsam.Values()
    for vertex in range(values.size()):
        p = their_values.atPose2(vertex)
        q = gtsam.Pose2(p.x() + rng.normal(0, 0.3), p.y() + rng.normal(0, 0.3),
                        p.theta() + rng.normal(0, 0.2))
        ours_at.insert(gtsam.symbol_shorthand.X(vertex), q)
        theirs_at.insert(vertex, q)
    assert graph.error(ours_at) == pytest.approx(theirs.error(theirs_at), rel=1e-12)


def _square(laps: int = 2, side: int = 4) -> np.ndarray:
    """True poses (laps*4*side + 1, 3): 1 m steps round a square, turning left at corners."""
    steps = []
    for _ in range(laps * 4):
        steps += [[1.0, 0.0, 0.0]] * (side - 1) + [[1.0, 0.0, np.pi / 2]]
    return se2.chain(np.zeros(3), np.array(steps))


def _square_problem(seed: int = 0, false_loop: bool = False) -> tuple[GraphProblem, np.ndarray]:
    """Noisy odometry round the square twice; loop edges from each second-lap node to the
    first-lap node at the same place (exact measurements of the truth)."""
    truth = _square()
    rng = np.random.default_rng(seed)
    n, lap = len(truth), (len(truth) - 1) // 2
    odom = se2.between(truth[:-1], truth[1:]) + rng.normal(0, [0.05, 0.02, 0.01], (n - 1, 3))
    edges = [(k, k + 1) for k in range(n - 1)] + [(k, k + lap) for k in range(0, lap + 1, 2)]
    meas = list(odom) + [se2.between(truth[i], truth[j]) for i, j in edges[n - 1:]]
    if false_loop:  # claims the corner (4, 0) and the opposite corner (0, 4) coincide
        edges.append((4, lap + 12))
        meas.append(np.zeros(3))
    info = [ODOMETRY_INFORMATION] * (n - 1) + [LOOP_INFORMATION] * (len(edges) - n + 1)
    kinds = ["odometry"] * (n - 1) + ["loop"] * (len(edges) - n + 1)
    start = se2.chain(truth[0], odom)
    return GraphProblem(np.arange(n), start, edges, meas, info, kinds), truth


def _position_rmse(poses: np.ndarray, truth: np.ndarray) -> float:
    return float(np.sqrt(np.mean(np.sum((poses[:, :2] - truth[:, :2]) ** 2, axis=1))))


def test_lm_pulls_the_square_to_the_truth_and_isam2_agrees():
    problem, truth = _square_problem()
    before = _position_rmse(problem.poses, truth)
    tight = dict(relative_error_tol=1e-12, absolute_error_tol=1e-12)
    lm = optimize(problem, method="lm", **tight)
    isam2 = optimize(problem, method="isam2", **tight)
    assert before > 0.15
    assert _position_rmse(lm.poses, truth) < 0.5 * before  # 0.28 here; without loops 1.0
    assert lm.final_error < lm.initial_error / 10
    assert np.allclose(isam2.poses[:, :2], lm.poses[:, :2], atol=1e-6)
    assert np.allclose(se2.wrap_angle(isam2.poses[:, 2] - lm.poses[:, 2]), 0.0, atol=1e-6)
    assert isam2.final_error == pytest.approx(lm.final_error, rel=1e-6)


@pytest.mark.parametrize("robust, robust_k, within", [
    ("huber", None, 0.2), ("cauchy", None, 0.05), ("dcs", 10.0, 0.05), ("gnc", None, 0.01)])
def test_robust_kernel_resists_a_false_loop(robust, robust_k, within):
    """Huber still pulls linearly on a 560 σ outlier (RMSE 0.20 m here); Cauchy and dynamic
    covariance scaling with Φ = 10 all but ignore it (0.05 m, as without it; DCS with the
    paper's Φ = 1: 0.17 m, as it also scales down the true loops); GNC drops it (as without
    it to 1e-6 m). Without a kernel: 2.35 m."""
    clean, truth = _square_problem()
    broken, _ = _square_problem(false_loop=True)
    good = _position_rmse(optimize(clean).poses, truth)
    plain = _position_rmse(optimize(broken).poses, truth)
    kept = _position_rmse(optimize(broken, robust=robust, robust_k=robust_k).poses, truth)
    assert plain > 10 * good and plain > 1.0
    assert kept < plain / 5 and kept < good + within


def test_gnc_drops_the_false_loop_alone_and_reports_the_truncated_loss():
    clean, _ = _square_problem()
    broken, _ = _square_problem(false_loop=True)
    kept = optimize(broken, robust="gnc")
    assert kept.outliers.tolist() == [len(broken.edges) - 1]  # the false loop, last edge
    assert optimize(clean, robust="gnc").outliers.size == 0
    # Dropped, not down-weighted: the clean optimum to 5e-13 (Cauchy: 9e-4 m off it).
    np.testing.assert_allclose(kept.poses, optimize(clean).poses, atol=1e-9)
    without = _square_problem()[0]
    without.poses = kept.poses
    # Truncated loss: the clean graph's error at the result plus the false loop's cap.
    cap = 0.5 * 11.3449
    assert kept.final_error == pytest.approx(graph_error(without) + cap, rel=1e-6)
    assert graph_error(GraphProblem(broken.ids, kept.poses, broken.edges, broken.measurements,
                                    broken.information, broken.kinds), "gnc") == pytest.approx(
        kept.final_error, rel=1e-12)
    assert kept.iterations >= 2  # the convex solve, then at least one step to drop the loop


def test_gnc_solves_are_read_from_gtsams_summary():
    # gtsam prints the loop index it stopped at: converged at k is k + 1 steps, after the
    # first solve; run out at the maximum is that many.
    assert gnc_solves("weightsConverged = true \nfinal iterations: 2\nfinal lambda: 0.002\n",
                      100) == 4
    assert gnc_solves("final iterations: 100\n", 100) == 101
    assert gnc_solves("GNC Optimizer stopped because maximum residual at initialization is "
                      "small.\n", 100) == 1
    assert gnc_solves("", 100) is None
    clean, _ = _square_problem()
    assert optimize(clean, robust="gnc").iterations >= 1


def test_gncs_summary_does_not_reach_stdout_and_stdout_comes_back(capfd):
    broken, _ = _square_problem(false_loop=True)
    print("before", flush=True)
    optimize(broken, robust="gnc")
    print("after", flush=True)
    out = capfd.readouterr().out
    assert "before" in out and "after" in out and "iterations" not in out


def test_gnc_is_batch_only():
    problem, _ = _square_problem()
    with pytest.raises(ValueError, match="needs method 'lm'"):
        optimize(problem, method="isam2", robust="gnc")
    with pytest.raises(ValueError, match="batch method"):
        IncrementalGraph(robust="gnc")


def test_between_factor_error_uses_the_xy_theta_information_order():
    """½ rᵀ Ω r with r = Log(z⁻¹ x_i⁻¹ x_j) in gtsam's (x, y, theta) tangent order."""
    info = np.array([[4.0, 0.5, 0.2], [0.5, 9.0, -0.3], [0.2, -0.3, 25.0]])
    problem = GraphProblem([0, 1], [[0, 0, 0], [1.3, 0.4, 0.5]], [[0, 1]],
                           [[1.0, 0.2, 0.3]], [info], ["odometry"], prior_information=None)
    graph, values = build_factor_graph(problem)
    xi, xj = (values.atPose2(gtsam.symbol_shorthand.X(k)) for k in (0, 1))
    r = gtsam.Pose2.Logmap(gtsam.Pose2(1.0, 0.2, 0.3).between(xi.between(xj)))
    assert graph.size() == 1
    assert graph.error(values) == pytest.approx(0.5 * r @ info @ r, rel=1e-12)


def test_robust_on_all_also_robustifies_odometry():
    problem, _ = _square_problem()
    graph, _ = build_factor_graph(problem, robust="huber", robust_on="all")
    loops_only, _ = build_factor_graph(problem, robust="huber", robust_on="loops")
    robust_type = gtsam.noiseModel.Robust
    odometry_factor = 1  # factor 0 is the prior, then the odometry edges come first
    assert isinstance(graph.at(odometry_factor).noiseModel(), robust_type)
    assert not isinstance(loops_only.at(odometry_factor).noiseModel(), robust_type)
    assert isinstance(loops_only.at(graph.size() - 1).noiseModel(), robust_type)
    assert not isinstance(graph.at(0).noiseModel(), robust_type)  # never the prior


def test_incremental_graph_online_gives_the_batch_answer():
    problem, _ = _square_problem()
    batch = optimize(problem, relative_error_tol=1e-12, absolute_error_tol=1e-12)
    online = IncrementalGraph(relinearize_threshold=1e-4)
    online.add_node(problem.poses[0])
    loops = {int(j): int(i) for (i, j), kind in zip(problem.edges, problem.kinds)
             if kind == "loop"}
    for e in np.flatnonzero(problem.kinds == "odometry"):
        i, j = problem.edges[e]
        guess = se2.compose(online.estimate[i] if len(online.estimate) > i else
                            problem.poses[i], problem.measurements[e])
        online.add_node(guess)
        online.add_between(i, j, problem.measurements[e], problem.information[e])
        if j in loops:
            loop = np.flatnonzero((problem.edges[:, 1] == j) & (problem.kinds == "loop"))[0]
            online.add_between(loops[j], j, problem.measurements[loop],
                               problem.information[loop], kind="loop")
        estimate = online.update()
        assert estimate.shape == (j + 1, 3)
    final = online.update(extra_updates=5)
    assert np.allclose(final[:, :2], batch.poses[:, :2], atol=1e-5)
    assert np.allclose(se2.wrap_angle(final[:, 2] - batch.poses[:, 2]), 0.0, atol=1e-5)


def test_incremental_graph_refuses_a_node_without_a_factor():
    online = IncrementalGraph()
    online.add_node(np.zeros(3))
    online.add_node(np.array([1.0, 0.0, 0.0]))
    with pytest.raises(ValueError, match="no factor"):
        online.update()


def test_equivalences_ignored_like_load2d_or_tied():
    graph = PoseGraph(ids=[0, 1, 2], poses=np.zeros((3, 3)), edges=[[1, 0], [2, 1], [0, 2]],
                      measurements=np.ones((3, 3)), information=np.tile(np.eye(3), (3, 1, 1)),
                      equivalences=[[2, 0]])
    ignored = from_pose_graph(graph)
    tied = from_pose_graph(graph, equivalences="tie")
    assert list(ignored.kinds) == ["odometry", "odometry", "loop"]
    assert len(tied.edges) == 4 and tied.kinds[-1] == "loop"
    assert tied.edges[-1].tolist() == [2, 0] and np.all(tied.measurements[-1] == 0)


def test_missing_gtsam_names_what_to_install(monkeypatch):
    problem, _ = _square_problem()
    monkeypatch.setitem(sys.modules, "gtsam", None)  # makes `import gtsam` fail
    for call in (lambda: optimize(problem), lambda: build_factor_graph(problem),
                 lambda: IncrementalGraph()):
        with pytest.raises(MissingDependencyError, match="pip install gtsam"):
            call()
    assert from_pose_graph(_read_small()).edges.shape == (1, 2)  # plain numpy, no gtsam


def _read_small() -> PoseGraph:
    return PoseGraph(ids=[5, 7], poses=np.zeros((2, 3)), edges=[[5, 7]],
                     measurements=np.zeros((1, 3)), information=np.eye(3)[None])
