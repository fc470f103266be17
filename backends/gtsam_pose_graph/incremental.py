"""iSAM2 for a backend that adds nodes and edges online: :class:`IncrementalGraph`.

Kaess et al., "iSAM2: Incremental smoothing and mapping using the Bayes tree", IJRR 31(2),
2012. Factors and noise models are those of :mod:`.optimizer`; gtsam is imported only when a
graph is built.
"""

from __future__ import annotations

from typing import Literal

import numpy as np

from backends.gtsam_pose_graph.optimizer import (
    KINDS, PRIOR_INFORMATION, Robust, RobustOn, _isam2, _NoiseModels, poses_from_values)
from toolkit.optional import require


class IncrementalGraph:
    """An online pose graph on gtsam's iSAM2 (Kaess et al. 2012): add, update, read.

    Node ``i`` (from 0, in :meth:`add_node` order) has key ``X(i)``; the first node gets a
    prior of ``prior_information`` at its guess. Between :meth:`update` calls, factors and
    nodes are queued; every queued node must be touched by a queued factor (iSAM2's rule).

    Parameters
    ----------
    prior_information : ndarray, shape (3, 3)
    robust, robust_k, robust_on
        See :func:`build_factor_graph`; not ``"gnc"``, which is batch only.
    relinearize_threshold : float
        Relinearise a variable whose step exceeds this (m, rad); gtsam's default is 0.1.
    relinearize_skip : int
        Check for relinearisation every this many updates.
    """

    def __init__(self, prior_information: np.ndarray = PRIOR_INFORMATION, robust: Robust = "none",
                 robust_k: float | None = None, robust_on: RobustOn = "loops",
                 relinearize_threshold: float = 0.01, relinearize_skip: int = 1) -> None:
        if robust == "gnc":
            raise ValueError("robust 'gnc' is a batch method; iSAM2 takes an M-estimator")
        self._gtsam = require("gtsam")
        self._models = _NoiseModels(self._gtsam, robust, robust_k)
        self._robust_on = robust_on
        self._prior_information = np.asarray(prior_information, dtype=float).reshape(3, 3)
        self._isam = _isam2(self._gtsam, relinearize_threshold, relinearize_skip)
        self._factors, self._values = self._gtsam.NonlinearFactorGraph(), self._gtsam.Values()
        self._pending: set[int] = set()
        self._n_nodes = 0
        self.estimate = np.zeros((0, 3))
        """Poses (V, 3) after the last :meth:`update` (V: nodes inserted by then)."""

    @property
    def n_nodes(self) -> int:
        """Nodes added so far, queued ones included."""
        return self._n_nodes

    def add_node(self, pose_guess: np.ndarray) -> int:
        """Queue a node at ``pose_guess`` (3,) ``(x, y, theta)``; returns its index."""
        gtsam, index = self._gtsam, self._n_nodes
        pose = gtsam.Pose2(*np.asarray(pose_guess, dtype=float).reshape(3).tolist())
        key = gtsam.symbol_shorthand.X(index)
        self._values.insert(key, pose)
        if index == 0:
            self._factors.add(gtsam.PriorFactorPose2(
                key, pose, self._models.get(self._prior_information, False)))
        else:
            self._pending.add(index)
        self._n_nodes += 1
        return index

    def add_between(self, i: int, j: int, measurement: np.ndarray, information: np.ndarray,
                    kind: Literal["odometry", "loop"] = "odometry") -> None:
        """Queue a between-factor: pose of node ``j`` measured in the frame of node ``i``.

        Parameters
        ----------
        i, j : int
            Node indices from :meth:`add_node`.
        measurement : ndarray, shape (3,)
            ``(dx, dy, dtheta)``, metres and radians.
        information : ndarray, shape (3, 3)
            Ordered ``(x, y, theta)``.
        kind : {"odometry", "loop"}
        """
        if kind not in KINDS:
            raise ValueError(f"kind must be among {KINDS}, got {kind!r}")
        if not (0 <= i < self._n_nodes and 0 <= j < self._n_nodes):
            raise ValueError(f"edge ({i}, {j}) names a node not added yet")
        gtsam = self._gtsam
        model = self._models.get(np.asarray(information, dtype=float).reshape(3, 3),
                                 self._robust_on == "all" or kind == "loop")
        self._factors.add(gtsam.BetweenFactorPose2(
            gtsam.symbol_shorthand.X(i), gtsam.symbol_shorthand.X(j),
            gtsam.Pose2(*np.asarray(measurement, dtype=float).reshape(3).tolist()), model))
        self._pending.difference_update((i, j))

    def update(self, extra_updates: int = 0) -> np.ndarray:
        """Hand the queued nodes and factors to iSAM2; returns the estimate (V, 3).

        Parameters
        ----------
        extra_updates : int
            Further ``ISAM2.update()`` calls (relinearisation steps) after the first.
        """
        if self._pending:
            raise ValueError(f"nodes {sorted(self._pending)} have no factor yet")
        self._isam.update(self._factors, self._values)
        for _ in range(extra_updates):
            self._isam.update()
        self._factors, self._values = self._gtsam.NonlinearFactorGraph(), self._gtsam.Values()
        keys = [self._gtsam.symbol_shorthand.X(i) for i in range(self._n_nodes)]
        self.estimate = poses_from_values(self._isam.calculateEstimate(), keys)
        return self.estimate
