"""2D pose-graph optimisation with gtsam: graph building, Levenberg–Marquardt and iSAM2.

A :class:`GraphProblem` is plain numpy (no gtsam objects), so it can be built, checked and
pickled without gtsam. :func:`build_factor_graph` turns it into gtsam's
``NonlinearFactorGraph`` and ``Values`` in the order of gtsam's examples
(``python/gtsam/examples/PlanarSLAMExample.py``): prior → between factors → loop closures →
initial values. :func:`optimize` then runs Levenberg–Marquardt or a batch iSAM2, and
:class:`~.incremental.IncrementalGraph` wraps iSAM2 for a backend that adds nodes online.

Each edge ``(i, j)`` with measurement ``z`` and information ``Ω`` is a ``BetweenFactor``
with error ``½‖Log(z⁻¹ ⊖ x_i⁻¹ x_j)‖²_Ω`` (Dellaert & Kaess, "Factor graphs for robot
perception", Found. Trends Robotics 6(1-2), 2017, eq. 1.9 and ch. 7). gtsam's ``Pose2``
tangent is ordered ``(x, y, theta)``, as :attr:`toolkit.types.PoseGraph.information` is,
so information matrices pass through unpermuted. iSAM2 is Kaess et al., "iSAM2: Incremental
smoothing and mapping using the Bayes tree", IJRR 31(2), 2012.

gtsam is imported only inside the functions that use it, through
:func:`toolkit.optional.require`.
"""

from __future__ import annotations

import contextlib
import os
import re
import sys
import tempfile
import threading
import time
from collections.abc import Iterator
from dataclasses import dataclass, field
from typing import Any, Literal

import numpy as np

from toolkit import se2
from toolkit.optional import require
from toolkit.types import PoseGraph

Robust = Literal["none", "huber", "cauchy", "dcs", "gnc"]
RobustOn = Literal["loops", "all"]
KINDS = ("odometry", "loop")
M_ESTIMATORS = ("huber", "cauchy", "dcs")
"""The robust choices that wrap each noise model; ``"gnc"`` weights whole factors instead."""
GNC_INLIER_CHI2 = 11.3449
"""χ² quantile at 0.99 for 3 degrees of freedom: a 2D pose edge whose residual is beyond it
is an outlier to GNC by default (``robust_k`` = its square root, 3.368 σ)."""

PRIOR_INFORMATION = np.diag([1e6, 1e6, 1e8])
"""Information of the prior on the first node: σ = 1 mm, 1 mm, 0.1 mrad (x, y, theta)."""
EQUIVALENCE_INFORMATION = np.diag([1e6, 1e6, 1e8])
"""Information of the identity between-factor that ties an ``EQUIV`` pair (``"tie"``)."""
ROBUST_K = {"huber": 1.345, "cauchy": 2.3849, "dcs": 1.0, "gnc": float(np.sqrt(GNC_INLIER_CHI2))}
"""Default thresholds: Huber and Cauchy at 95 % asymptotic efficiency on Gaussian noise, in σ;
for dynamic covariance scaling, Φ = 1 in χ² units, the value of Agarwal et al., "Robust map
optimization using dynamic covariance scaling", ICRA 2013; for GNC, the residual in σ beyond
which an edge is an outlier (:data:`GNC_INLIER_CHI2`)."""


@dataclass(eq=False)
class GraphProblem:
    """A 2D pose graph as arrays, ready for :func:`build_factor_graph`.

    Attributes
    ----------
    ids : ndarray of int, shape (V,)
        Node ids, non-negative and unique; node ``i`` gets gtsam key ``X(ids[i])``.
    poses : ndarray, shape (V, 3)
        Initial poses ``(x, y, theta)``, metres and radians.
    edges : ndarray of int, shape (E, 2)
        ``(i, j)`` *indices* into ``ids`` of each relative-pose factor.
    measurements : ndarray, shape (E, 3)
        Measured pose of ``j`` in the frame of ``i``.
    information : ndarray, shape (E, 3, 3)
        Information matrices, ordered ``(x, y, theta)``.
    kinds : ndarray of str, shape (E,)
        ``"odometry"`` or ``"loop"``; robust kernels apply to loops only by default.
    prior_index : int
        Index of the node held by the prior (at its initial pose).
    prior_information : ndarray, shape (3, 3), or None
        Information of that prior; ``None`` for no prior (the gauge is then left to LM's
        damping, as in a graph from ``gtsam.load2D``).
    """

    ids: np.ndarray
    poses: np.ndarray
    edges: np.ndarray
    measurements: np.ndarray
    information: np.ndarray
    kinds: np.ndarray
    prior_index: int = 0
    prior_information: np.ndarray | None = field(
        default_factory=lambda: PRIOR_INFORMATION.copy())

    def __post_init__(self) -> None:
        self.ids = np.asarray(self.ids, dtype=np.int64).reshape(-1)
        self.poses = np.asarray(self.poses, dtype=float).reshape(-1, 3)
        self.edges = np.asarray(self.edges, dtype=np.int64).reshape(-1, 2)
        self.measurements = np.asarray(self.measurements, dtype=float).reshape(-1, 3)
        self.information = np.asarray(self.information, dtype=float).reshape(-1, 3, 3)
        self.kinds = np.asarray(self.kinds, dtype=str).reshape(-1)
        if self.prior_information is not None:
            self.prior_information = np.asarray(self.prior_information, float).reshape(3, 3)
        n, e = len(self.ids), len(self.edges)
        if len(self.poses) != n or n == 0:
            raise ValueError(f"{len(self.poses)} poses for {n} ids (need one each, at least one)")
        if not (len(self.measurements) == len(self.information) == len(self.kinds) == e):
            raise ValueError("edges, measurements, information and kinds differ in length")
        if len(np.unique(self.ids)) != n or (n and self.ids.min() < 0):
            raise ValueError("node ids must be unique and non-negative")
        if e and (self.edges.min() < 0 or self.edges.max() >= n):
            raise ValueError("edge indices must lie in [0, V)")
        if not np.isin(self.kinds, KINDS).all():
            raise ValueError(f"edge kinds must be among {KINDS}")
        if not 0 <= self.prior_index < n:
            raise ValueError(f"prior_index {self.prior_index} outside [0, {n})")


def from_pose_graph(
    graph: PoseGraph, equivalences: Literal["ignore", "tie"] = "ignore", prior: bool = True
) -> GraphProblem:
    """The :class:`GraphProblem` of a pose graph read by :func:`toolkit.io.read_pose_graph`.

    An edge between nodes adjacent in file order is ``"odometry"``, any other a ``"loop"``.
    The prior, if any, holds the first node at its initial pose.

    Parameters
    ----------
    graph : PoseGraph
    equivalences : {"ignore", "tie"}
        What to do with TORO ``EQUIV`` pairs. ``"ignore"`` (default) matches
        ``gtsam.load2D``, which skips ``EQUIV`` lines (checked: w100.graph and w10000.graph
        load as exactly their ``EDGE2`` factors and ``VERTEX2`` values). ``"tie"`` adds an
        identity between-factor of :data:`EQUIVALENCE_INFORMATION` per pair, as a loop.
    prior : bool
        Add the :data:`PRIOR_INFORMATION` prior on the first node (default). ``False`` gives
        exactly the factors of ``gtsam.load2D``; on w10000 the prior costs LM one iteration
        more (8 instead of 7) for the same final error to 1e-9 relative.

    Returns
    -------
    GraphProblem
    """
    order = np.argsort(graph.ids)
    edges = order[np.searchsorted(graph.ids, graph.edges, sorter=order)]
    measurements, information = graph.measurements, graph.information
    if equivalences == "tie" and len(graph.equivalences):
        tied = order[np.searchsorted(graph.ids, graph.equivalences, sorter=order)]
        edges = np.concatenate([edges, tied])
        measurements = np.concatenate([measurements, np.zeros((len(tied), 3))])
        information = np.concatenate(
            [information, np.broadcast_to(EQUIVALENCE_INFORMATION, (len(tied), 3, 3))])
    elif equivalences not in ("ignore", "tie"):
        raise ValueError(f"equivalences must be 'ignore' or 'tie', got {equivalences!r}")
    kinds = np.where(np.abs(edges[:, 0] - edges[:, 1]) == 1, "odometry", "loop")
    return GraphProblem(graph.ids, graph.poses, edges, measurements, information, kinds,
                        prior_information=PRIOR_INFORMATION.copy() if prior else None)


class _NoiseModels:
    """gtsam noise models, one per distinct information matrix (many edges share one).

    ``Gaussian.Information(Ω, smart=True)`` reduces to a ``Unit``, ``Isotropic`` or
    ``Diagonal`` model where it can, as ``gtsam.load2D`` does; a robust model wraps it as
    ``Robust.Create(mEstimator.Huber.Create(k), base)``. ``"gnc"`` wraps nothing: GNC
    weights the plain Gaussian factors itself.
    """

    def __init__(self, gtsam: Any, robust: Robust, robust_k: float | None) -> None:
        if robust not in ("none", *ROBUST_K):
            names = ", ".join(repr(name) for name in ("none", *ROBUST_K))
            raise ValueError(f"robust must be one of {names}, got {robust!r}")
        self._gtsam, self._cache = gtsam, {}
        self._estimator = None
        if robust in M_ESTIMATORS:
            k = ROBUST_K[robust] if robust_k is None else float(robust_k)
            family = {"huber": gtsam.noiseModel.mEstimator.Huber,
                      "cauchy": gtsam.noiseModel.mEstimator.Cauchy,
                      "dcs": gtsam.noiseModel.mEstimator.DCS}[robust]
            self._estimator = family.Create(k)

    def get(self, information: np.ndarray, robustify: bool) -> Any:
        robustify = robustify and self._estimator is not None
        key = (information.tobytes(), robustify)
        if key not in self._cache:
            model = self._gtsam.noiseModel.Gaussian.Information(information)
            if robustify:
                model = self._gtsam.noiseModel.Robust.Create(self._estimator, model)
            self._cache[key] = model
        return self._cache[key]


def _keys(gtsam: Any, ids: np.ndarray) -> list[int]:
    return [gtsam.symbol_shorthand.X(int(i)) for i in ids]


def _robustified(problem: GraphProblem, robust_on: RobustOn) -> tuple[np.ndarray, np.ndarray]:
    """The factors of :func:`build_factor_graph`'s graph, in its order (the prior first if
    any, then the odometry edges, then the loops, each group in ``problem`` order): whether
    each is robustified, and its edge index (-1 for the prior). Returns ``(mask (F,) bool,
    edge (F,) int)``."""
    order = np.concatenate([np.flatnonzero(problem.kinds == kind) for kind in KINDS])
    edge = np.concatenate([[-1], order]) if problem.prior_information is not None else order
    kinds = np.where(edge >= 0, problem.kinds[np.maximum(edge, 0)], "prior")
    mask = (kinds == "loop") | ((kinds == "odometry") & (robust_on == "all"))
    return mask, edge.astype(np.int64)


def build_factor_graph(
    problem: GraphProblem, robust: Robust = "none", robust_k: float | None = None,
    robust_on: RobustOn = "loops",
) -> tuple[Any, Any]:
    """gtsam's factor graph and initial values of ``problem``.

    Parameters
    ----------
    problem : GraphProblem
    robust : {"none", "huber", "cauchy", "dcs", "gnc"}
        M-estimator wrapped around the Gaussian noise of the robustified edges; ``"gnc"``
        leaves them Gaussian, for :func:`optimize`'s graduated non-convexity.
    robust_k : float, optional
        Its threshold: in whitened units (σ) for Huber, Cauchy and GNC, Φ in χ² units for
        DCS; default :data:`ROBUST_K`.
    robust_on : {"loops", "all"}
        Robustify loop edges only, or every between-factor (never the prior).

    Returns
    -------
    graph : gtsam.NonlinearFactorGraph
        Prior (if any), then the odometry between-factors, then the loop closures, each group in
        ``problem`` order.
    values : gtsam.Values
        The initial poses, keyed ``X(id)``.
    """
    gtsam = require("gtsam")
    keys = _keys(gtsam, problem.ids)
    models = _NoiseModels(gtsam, robust, robust_k)
    graph = gtsam.NonlinearFactorGraph()
    p = problem.prior_index
    for robustify, e in zip(*_robustified(problem, robust_on)):
        if e < 0:
            graph.add(gtsam.PriorFactorPose2(keys[p], gtsam.Pose2(*problem.poses[p].tolist()),
                                             models.get(problem.prior_information, False)))
            continue
        i, j = problem.edges[e]
        graph.add(gtsam.BetweenFactorPose2(
            keys[i], keys[j], gtsam.Pose2(*problem.measurements[e].tolist()),
            models.get(problem.information[e], bool(robustify))))
    values = gtsam.Values()
    for key, pose in zip(keys, problem.poses.tolist()):
        values.insert(key, gtsam.Pose2(*pose))
    return graph, values


def lm_params(max_iterations: int = 100, relative_error_tol: float = 1e-5,
              absolute_error_tol: float = 1e-5) -> Any:
    """``gtsam.LevenbergMarquardtParams``: gtsam's defaults unless overridden.

    The defaults are gtsam 4.3's (100 iterations, both tolerances 1e-5, λ₀ = 1e-5, factor
    10, multifrontal Cholesky, COLAMD); with them ``load2D`` + LM gives w100 38.54 → 0.5689
    and w10000 2.76e7 → 144.867.
    """
    params = require("gtsam").LevenbergMarquardtParams()
    params.setMaxIterations(int(max_iterations))
    params.setRelativeErrorTol(float(relative_error_tol))
    params.setAbsoluteErrorTol(float(absolute_error_tol))
    return params


@dataclass
class OptimizeResult:
    """What :func:`optimize` returns.

    Attributes
    ----------
    poses : ndarray, shape (V, 3)
        Optimised poses in ``problem`` order, theta wrapped to ``[-pi, pi)``.
    initial_error, final_error : float
        gtsam's graph error ``Σ ½‖r‖²_Ω`` (robust loss where robust; for GNC the truncated
        loss of :func:`graph_error`) at start and end.
    iterations : int or None
        LM iterations, or iSAM2 ``update`` calls; for GNC the LM solves it made
        (:func:`gnc_solves`: gtsam does not count the LM iterations inside them), None if
        gtsam's summary of the run could not be read.
    seconds : float
        Wall time of the optimisation only: not building, not the initial and final error.
        For iSAM2 it includes the error evaluation of the convergence test after each update.
    method : str
    outliers : ndarray of int, shape (O,)
        GNC only: indices into ``problem.edges`` of the edges it judged outliers (final
        weight under ½); empty otherwise.
    """

    poses: np.ndarray
    initial_error: float
    final_error: float
    iterations: int | None
    seconds: float
    method: str
    outliers: np.ndarray = field(default_factory=lambda: np.zeros(0, dtype=np.int64))


def poses_from_values(values: Any, keys: list[int]) -> np.ndarray:
    """Poses (V, 3) of ``keys`` from gtsam ``Values`` holding exactly those Pose2 keys."""
    gtsam = require("gtsam")
    sorted_poses = np.asarray(gtsam.utilities.extractPose2(values), dtype=float).reshape(-1, 3)
    if len(sorted_poses) != len(keys):
        raise ValueError(f"values hold {len(sorted_poses)} poses for {len(keys)} keys")
    poses = np.empty_like(sorted_poses)
    poses[np.argsort(np.asarray(keys, dtype=np.uint64), kind="stable")] = sorted_poses
    poses[:, 2] = se2.wrap_angle(poses[:, 2])
    return poses


def optimize(
    problem: GraphProblem, method: Literal["lm", "isam2"] = "lm", robust: Robust = "none",
    robust_k: float | None = None, robust_on: RobustOn = "loops", max_iterations: int = 100,
    relative_error_tol: float = 1e-5, absolute_error_tol: float = 1e-5,
    relinearize_threshold: float = 0.0,
) -> OptimizeResult:
    """Optimise a pose graph with Levenberg–Marquardt or (batch) iSAM2.

    ``"lm"`` is ``gtsam.LevenbergMarquardtOptimizer`` with :func:`lm_params`; with
    ``robust="gnc"`` it is ``gtsam.GncLMOptimizer`` over the same LM (:func:`_gnc`). ``"isam2"``
    inserts the whole graph in one ``ISAM2.update`` and then calls ``update()`` again
    (each a relinearisation of the variables whose step exceeds ``relinearize_threshold``,
    and a re-solve; Kaess et al. 2012, Alg. 1) until the error decrease falls below a
    tolerance, as LM's test does, or ``max_iterations`` calls.

    Parameters
    ----------
    problem : GraphProblem
    method : {"lm", "isam2"}
    robust, robust_k, robust_on
        See :func:`build_factor_graph`.
    max_iterations : int
    relative_error_tol, absolute_error_tol : float
        Stop when the error decreases by less than this (relative, absolute).
    relinearize_threshold : float
        iSAM2 only: relinearise a variable whose tangent step exceeds this (m, rad); 0
        relinearises all, which makes the repeated updates Gauss–Newton iterations.

    Returns
    -------
    OptimizeResult
    """
    if method not in ("lm", "isam2"):
        raise ValueError(f"method must be 'lm' or 'isam2', got {method!r}")
    if robust == "gnc" and method != "lm":
        raise ValueError("robust 'gnc' is a batch method: it needs method 'lm'")
    gtsam = require("gtsam")
    graph, values = build_factor_graph(problem, robust, robust_k, robust_on)
    if robust == "gnc":
        return _gnc(gtsam, problem, graph, values, _gnc_threshold(robust_k), robust_on,
                    lm_params(max_iterations, relative_error_tol, absolute_error_tol))
    initial_error = graph.error(values)
    if method == "lm":
        params = lm_params(max_iterations, relative_error_tol, absolute_error_tol)
        start = time.perf_counter()
        optimizer = gtsam.LevenbergMarquardtOptimizer(graph, values, params)
        result = optimizer.optimize()
        seconds, iterations = time.perf_counter() - start, optimizer.iterations()
    else:
        start = time.perf_counter()
        result, iterations = _batch_isam2(gtsam, graph, values, max_iterations,
                                          relative_error_tol, absolute_error_tol,
                                          relinearize_threshold)
        seconds = time.perf_counter() - start
    return OptimizeResult(poses_from_values(result, _keys(gtsam, problem.ids)), initial_error,
                          graph.error(result), int(iterations), seconds, method)


def _gnc_threshold(robust_k: float | None) -> float:
    """GNC's inlier cost threshold ``c̄²`` (gtsam's ``barcSq``, in units of the factor
    error ½‖r‖²) for a residual of ``robust_k`` σ (default :data:`ROBUST_K`)."""
    k = ROBUST_K["gnc"] if robust_k is None else float(robust_k)
    return 0.5 * k * k


def _truncated_error(graph: Any, values: Any, robustified: np.ndarray, barc_sq: float
                     ) -> float:
    """``Σ e_f`` over the known inliers plus ``Σ min(e_f, c̄²)`` over the robustified
    factors: the truncated least-squares loss that GNC minimises (Yang et al. 2020, eq. 4)."""
    errors = np.array([graph.at(int(f)).error(values) for f in np.flatnonzero(robustified)])
    return float(graph.error(values) - errors.sum() + np.minimum(errors, barc_sq).sum())


def graph_error(problem: GraphProblem, robust: Robust = "none", robust_k: float | None = None,
                robust_on: RobustOn = "loops") -> float:
    """The graph error of ``problem`` at its poses, as :func:`optimize` reports it."""
    graph, values = build_factor_graph(problem, robust, robust_k, robust_on)
    if robust != "gnc":
        return float(graph.error(values))
    return _truncated_error(graph, values, _robustified(problem, robust_on)[0],
                            _gnc_threshold(robust_k))


def _gnc(gtsam: Any, problem: GraphProblem, graph: Any, values: Any, barc_sq: float,
         robust_on: RobustOn, params: Any) -> OptimizeResult:
    """Graduated non-convexity with the truncated least-squares loss: Yang, Antonante,
    Tzoumas & Carlone, "Graduated non-convexity for robust spatial perception", RA-L 5(2),
    2020, Alg. 1, as gtsam's ``GncLMOptimizer``.

    The robustified factors start convex (μ small, every factor weighted) and are made
    non-convex step by step; each step is an LM solve and a closed-form weight update, so
    that at the end a factor whose error is above ``barc_sq`` has weight 0, one below it 1.
    The prior and the factors that are not robustified are known inliers.
    """
    robustified, edge = _robustified(problem, robust_on)
    gnc_params = gtsam.GncLMParams(params)
    gnc_params.setLossType(gtsam.GncLossType.TLS)
    gnc_params.setKnownInliers(np.flatnonzero(~robustified).tolist())
    gnc_params.setVerbosityGNC(gtsam.GncLMParams.Verbosity.SUMMARY)
    initial_error = _truncated_error(graph, values, robustified, barc_sq)
    start = time.perf_counter()
    optimizer = gtsam.GncLMOptimizer(graph, values, gnc_params)
    optimizer.setInlierCostThresholds(barc_sq)
    with _captured_stdout() as summary:
        result = optimizer.optimize()
    seconds = time.perf_counter() - start
    weights = np.asarray(optimizer.getWeights(), dtype=float)
    outliers = np.sort(edge[robustified & (weights < 0.5)])
    return OptimizeResult(poses_from_values(result, _keys(gtsam, problem.ids)), initial_error,
                          _truncated_error(graph, result, robustified, barc_sq),
                          gnc_solves(summary[0], gnc_params.maxIterations), seconds, "lm",
                          outliers)


def gnc_solves(summary: str, max_iterations: int) -> int | None:
    """LM solves of one GNC run, from what gtsam prints at ``Verbosity.SUMMARY``.

    gtsam's ``GncOptimizer::optimize`` makes one LM solve with every weight at 1, then one per
    step of its loop, and prints the loop index it stopped at (``final iterations: k``; k
    steps were made if the loop ran out at ``max_iterations``, k + 1 if it converged). It
    prints ``GNC Optimizer stopped because …`` instead when it stops after the first solve.
    Its Python binding exposes no count.

    Returns
    -------
    int or None
        None if neither line is there (another gtsam's wording).
    """
    found = re.search(r"final iterations: (\d+)", summary)
    if found is not None:
        last = int(found.group(1))
        return 1 + (last + 1 if last < max_iterations else max_iterations)
    return 1 if "GNC Optimizer stopped because" in summary else None


#: File descriptor 1 is the process's: one capture at a time.
_STDOUT_LOCK = threading.Lock()


@contextlib.contextmanager
def _captured_stdout() -> Iterator[list[str]]:
    """Whatever is written to file descriptor 1 inside the block (C++ ``std::cout``
    included), as the one string of the yielded list once the block ends. Other threads'
    output to it in the meantime is captured too; the runner's workers are single-threaded
    processes."""
    with _STDOUT_LOCK, tempfile.TemporaryFile() as sink:
        sys.stdout.flush()
        saved = os.dup(1)
        captured: list[str] = []
        os.dup2(sink.fileno(), 1)
        try:
            yield captured
        finally:
            os.dup2(saved, 1)
            os.close(saved)
            sink.seek(0)
            captured.append(sink.read().decode(errors="replace"))


def _isam2(gtsam: Any, relinearize_threshold: float, relinearize_skip: int) -> Any:
    params = gtsam.ISAM2Params()
    params.setRelinearizeThreshold(float(relinearize_threshold))
    params.relinearizeSkip = int(relinearize_skip)
    return gtsam.ISAM2(params)


def _batch_isam2(gtsam, graph, values, max_iterations, rel_tol, abs_tol, threshold):
    """iSAM2 with everything inserted at once, then ``update()`` until converged."""
    isam = _isam2(gtsam, threshold, 1)
    isam.update(graph, values)
    estimate = isam.calculateEstimate()
    error, iterations = graph.error(estimate), 1
    while iterations < max_iterations:
        isam.update()
        iterations += 1
        estimate = isam.calculateEstimate()
        new_error = graph.error(estimate)
        decrease, error = error - new_error, new_error
        if abs(decrease) < abs_tol or abs(decrease) < rel_tol * max(error, 1e-300):
            break
    return estimate, iterations
