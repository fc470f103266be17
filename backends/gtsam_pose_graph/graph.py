"""The growing pose graph of the ``gtsam-pose-graph`` backend: :class:`GrowingGraph`.

Factor arrays for a :class:`~.optimizer.GraphProblem` (prior → odometry → loops → initial
values, gtsam's example order, built by :func:`~.optimizer.build_factor_graph`) and the current
estimate, kept up to date by batch Levenberg-Marquardt every ``optimize_every`` loops or by
iSAM2 at every node (Kaess et al., "iSAM2: Incremental smoothing and mapping using the Bayes
tree", IJRR 2012).
"""

from __future__ import annotations

from typing import Any

import numpy as np

from backends.gtsam_pose_graph.config import GtsamPoseGraphConfig
from backends.gtsam_pose_graph.frontend import supported_loops
from backends.gtsam_pose_graph.incremental import IncrementalGraph
from backends.gtsam_pose_graph.optimizer import GraphProblem, graph_error, optimize


class GrowingGraph:
    """The growing graph: factor arrays for a :class:`GraphProblem`, and the estimate.

    With ``optimizer="isam2"`` every :meth:`update` hands the new node and its factors to
    an :class:`IncrementalGraph`; with ``"lm"`` it re-optimises the whole graph by LM after
    every ``optimize_every`` loops.

    Parameters
    ----------
    config : GtsamPoseGraphConfig
    initial_pose : ndarray, shape (3,)
        Pose of node 0, held by the prior.
    capacity : int
        Most nodes (the number of key scans).
    """

    def __init__(self, config: GtsamPoseGraphConfig, initial_pose: np.ndarray, capacity: int):
        self.config = config
        self.poses = np.zeros((capacity, 3))
        """Current estimate; rows ``[:n]`` are valid."""
        self.guesses = np.zeros((capacity, 3))
        self.edges: list[tuple[int, int]] = []
        self.measurements: list[np.ndarray] = []
        self.information: list[np.ndarray] = []
        self.kinds: list[str] = []
        self.n, self.loops_pending, self.optimizations = 0, 0, 0
        self.suspended = np.zeros(0, dtype=np.int64)
        """Edge indices of the loops the latest optimisation left out (:meth:`suspects`)."""
        self.isam = None
        if config.optimizer == "isam2":
            self.isam = IncrementalGraph(robust=config.robust, robust_k=config.robust_k,
                                         relinearize_threshold=config.relinearize_threshold)
        self.add_node(initial_pose)

    def add_node(self, guess: np.ndarray) -> int:
        """Add node ``n`` at ``guess`` (3,); returns its index."""
        index = self.n
        self.poses[index] = self.guesses[index] = guess
        if self.isam is not None:
            self.isam.add_node(guess)
        self.n += 1
        return index

    def add_edge(self, i: int, j: int, measurement: np.ndarray, information: np.ndarray,
                 kind: str) -> None:
        """Pose of node ``j`` in the frame of node ``i``, (3,), with information (3, 3)."""
        self.edges.append((i, j))
        self.measurements.append(np.asarray(measurement, dtype=float))
        self.information.append(np.asarray(information, dtype=float))
        self.kinds.append(kind)
        if self.isam is not None:
            self.isam.add_between(i, j, measurement, information, kind)
        self.loops_pending += kind == "loop"

    def update(self) -> None:
        """Bring the estimate up to date after a node and its edges were added."""
        closed = self.loops_pending > 0
        if self.isam is not None:
            extra = self.config.isam2_extra_updates if closed else 0
            self.poses[: self.n] = self.isam.update(extra_updates=extra)
            self.optimizations += 1
            self.loops_pending = 0
        elif self.config.optimize_every and self.loops_pending >= self.config.optimize_every:
            self.optimize()

    def problem(self, poses: np.ndarray | None = None) -> GraphProblem:
        """The graph so far as a :class:`GraphProblem` at ``poses`` (default: the guesses)."""
        poses = self.guesses[: self.n] if poses is None else poses
        return GraphProblem(np.arange(self.n), poses, np.asarray(self.edges).reshape(-1, 2),
                            np.asarray(self.measurements).reshape(-1, 3),
                            np.asarray(self.information).reshape(-1, 3, 3), self.kinds)

    def optimize(self) -> dict[str, Any]:
        """Batch LM (or GNC over LM) from the current estimate, without the loops that
        :meth:`suspects` leaves out; returns its figures, with ``loops_rejected``: the loop
        edges (i, j) that GNC judged outliers or that were left out (empty for a kernel),
        and ``loops_suspended``: those left out."""
        problem = self.problem(self.poses[: self.n])
        self.suspended = self.suspects(problem)
        kept = self.kept_edges()
        result = optimize(self._without_suspended(problem), "lm", self.config.robust,
                          self.config.robust_k)
        self.poses[: self.n] = result.poses
        self.optimizations += 1
        self.loops_pending = 0
        rejected = np.sort(np.concatenate([self.suspended, kept[result.outliers]]))
        return {"iterations": result.iterations, "final_error": result.final_error,
                "optimize_seconds": result.seconds,
                "loops_rejected": problem.edges[rejected].tolist(),
                "loops_suspended": problem.edges[self.suspended].tolist()}

    def suspects(self, problem: GraphProblem) -> np.ndarray:
        """Edge indices (S,) of the loops to leave out of this optimisation: those that GNC
        with ``suspect_robust_k`` calls outliers and no other loop supports
        (:func:`~.frontend.supported_loops`). Empty when ``suspect_robust_k`` is None."""
        cfg = self.config
        if cfg.suspect_robust_k is None or not np.any(problem.kinds == "loop"):
            return np.zeros(0, dtype=np.int64)
        outliers = optimize(problem, "lm", "gnc", cfg.suspect_robust_k).outliers
        supported = supported_loops(problem.edges, problem.measurements,
                                    problem.kinds == "loop", problem.poses,
                                    cfg.loop_support_nodes, cfg.loop_verify_xy,
                                    cfg.loop_verify_theta, judged=outliers)
        return outliers[~supported[outliers]]

    def finish(self) -> dict[str, Any]:
        """Final optimisation (LM) or the iSAM2 estimate; the graph error before and after."""
        if self.isam is None:
            figures = self.optimize()
        else:
            figures = {"iterations": self.optimizations, "optimize_seconds": None,
                       "final_error": self.error(self.poses[: self.n]), "loops_rejected": [],
                       "loops_suspended": []}
        figures["initial_error"] = self.error(self.guesses[: self.n])
        return figures

    def error(self, poses: np.ndarray) -> float:
        """gtsam's graph error at ``poses`` (V, 3), robust loss included, over the edges of
        the latest optimisation (the loops it left out are not counted)."""
        return graph_error(self._without_suspended(self.problem(poses)), self.config.robust,
                           self.config.robust_k)

    def kept_edges(self) -> np.ndarray:
        """Indices (K,) of the edges that are not in :attr:`suspended`, increasing."""
        return np.setdiff1d(np.arange(len(self.edges)), self.suspended)

    def _without_suspended(self, problem: GraphProblem) -> GraphProblem:
        """``problem`` without the edges in :attr:`suspended` (itself if there are none)."""
        if not self.suspended.size:
            return problem
        return _with_edges(problem, self.kept_edges())


def _with_edges(problem: GraphProblem, edges: np.ndarray) -> GraphProblem:
    """``problem`` with only the edges of index ``edges`` (K,), in their order."""
    return GraphProblem(problem.ids, problem.poses, problem.edges[edges],
                        problem.measurements[edges], problem.information[edges],
                        problem.kinds[edges], problem.prior_index, problem.prior_information)
