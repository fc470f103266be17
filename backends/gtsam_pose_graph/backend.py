"""The ``gtsam-pose-graph`` backend: a pose graph over key scans, optimised by gtsam.

Front end (:mod:`.frontend`, :mod:`.matching`). Every key scan is a node. Its odometry edge
is the match of its scan against a submap of the previous key scans (and sparse older ones),
started from the wheel odometry (Olson, "Real-time correlative scan matching", ICRA 2009,
refined by point-to-line ICP; :mod:`toolkit.scanmatch`), with a wide retry where that match
sits on its window's edge; the wheel odometry is a second, gated edge, and the only one
where the match fails. Old nodes near the new one on the current estimate are loop
candidates. The new scan is matched against a submap round each, first coarsely in a window
that grows with the drift the graph allows between the two nodes (its effective resistance),
then finely; the match is kept if it beats the match at the current estimate in
log-posterior, scores well, lies inside the window, is not ambiguous over the window,
survives the reverse match and, if it moves the estimate, the free-space check. Loop edges
are kept or dropped by graduated non-convexity (``robust: gnc``, the default; Yang et al.,
RA-L 2020), or carry a robust noise model (Cauchy, Huber, DCS), so that a false loop that
passes all this does little harm (Sunderhauf & Protzel, IROS 2012; Agarwal et al., ICRA
2013).

Back end (:mod:`.graph`, :mod:`.optimizer`): factors in gtsam's example order, prior →
odometry → loops → initial values (Dellaert & Kaess, "Factor graphs for robot perception",
2017), then batch Levenberg-Marquardt (after every ``optimize_every`` loops, so that the loop
search sees a corrected estimate, and at the end) or iSAM2 at every node (Kaess et al.,
IJRR 2012).
"""

from __future__ import annotations

import logging
import time
from collections.abc import Sequence
from typing import Any

import numpy as np

from backends.gtsam_pose_graph import frontend, matching, refine
from backends.gtsam_pose_graph.config import GtsamPoseGraphConfig
from backends.gtsam_pose_graph.graph import GrowingGraph
from toolkit import se2
from toolkit.backend import Backend, Estimate, Progress
from toolkit.errors import NotApplicableError
from toolkit.optional import require
from toolkit.registry import register_backend
from toolkit.scanmatch import MatchResult
from toolkit.types import Log, PoseGraph, Scans, Trajectory

logger = logging.getLogger(__name__)

#: An injected loop: ``(node_i, node_j, measurement (3,), information (3, 3) or None)``.
InjectedLoop = tuple[int, int, Sequence[float], Any]
#: Cell of the free-space grid of the loop check (matching.free_space_violation), m.
FREE_SPACE_RESOLUTION = 0.1
#: Key-to-key steps shorter than this (wheel odometry) give no sample of the wheel scale, m.
WHEEL_SCALE_MIN_TRAVEL = 0.2
#: The wheel scale is applied once this many samples are in.
WHEEL_SCALE_MIN_SAMPLES = 20
#: Consecutive matches closer than this are one optimum (odometry_start_margin), m and rad.
SAME_MATCH_XY, SAME_MATCH_THETA = 0.05, 0.02
#: Why a loop candidate was refused, or "accepted" (diagnostics ``loop_verdicts``).
VERDICTS = ("accepted", "search", "border", "score", "ambiguous", "reverse", "free_space")


@register_backend("gtsam-pose-graph", config=GtsamPoseGraphConfig, needs={"odometry", "scans"})
class GtsamPoseGraphBackend(Backend):
    """Scan-matching pose graph over key scans, with loop closures, optimised by gtsam.

    Parameters
    ----------
    config : GtsamPoseGraphConfig, optional
    injected_loops : sequence of (i, j, measurement, information), optional
        Extra loop edges, added with the edges of node ``j`` whatever the loop search finds:
        pose ``measurement`` (3,) of key node ``j`` in the frame of key node ``i < j``, with
        ``information`` (3, 3), or None for the floor (``min_sigma_xy``, ``min_sigma_theta``).
        A test hook: a deliberately false loop shows what the robust kernel is for.
    """

    config: GtsamPoseGraphConfig

    def __init__(self, config: GtsamPoseGraphConfig | None = None,
                 injected_loops: Sequence[InjectedLoop] = ()):
        super().__init__(config)
        self.injected_loops = list(injected_loops)
        cfg = self.config
        self._matcher = matching.GraphMatcher(
            cfg.covariance_extent_xy, cfg.odometry_matcher.resolution,
            cfg.covariance_extent_theta, cfg.covariance_points)

    def run(self, log: Log, rng: np.random.Generator, progress: Progress | None = None) -> Estimate:
        """Build and optimise the graph; every log step gets a pose.

        The one random choice is the offset of the submaps' voxel lattice
        (``submap_lattice: seeded``), drawn from ``rng``.

        Diagnostics: ``key_nodes``, ``key_steps`` (log step of each node), ``loops_proposed``
        (candidate matches tried), ``loops_accepted``, ``loops`` (``[i, j, score]`` per
        accepted loop), ``loop_verdicts`` (count per verdict, :data:`VERDICTS`),
        ``loops_rejected`` (``[i, j]`` per loop edge that ``robust: gnc`` judged an outlier
        in the final optimisation, or left out of it; empty under a kernel),
        ``loops_suspended`` (those left out: ``suspect_robust_k``), ``loops_injected``,
        ``odometry_fallbacks`` (wheel edge only), ``odometry_retries``,
        ``odometry_velocity_starts`` (consecutive matches kept from the previous key step),
        ``wheel_edges_gated``, ``wheel_scale`` (the last scale applied to the wheel
        odometry, 1 if none), ``optimizations``, ``iterations`` (of the final optimisation:
        LM's iterations, GNC's LM solves; under iSAM2 its updates), ``initial_error`` and
        ``final_error`` (gtsam's graph error at the front end's poses and at the result,
        both over the edges of the final optimisation),
        ``submap_lattice`` (the lattice offset, cells),
        ``scans_refined`` (with ``interpolation: match``: scans between keys whose match was
        kept),
        ``seconds`` (wall time of the whole run), ``config``.
        """
        started = time.perf_counter()
        if log.scans is None:
            raise NotApplicableError("gtsam-pose-graph needs laser scans")
        require("gtsam")
        keys, wheel = self._start(log, rng)
        graph = GrowingGraph(self.config, log.initial_pose, len(keys))
        for n in range(1, len(keys)):
            self._add_key_node(graph, n, wheel[n - 1])
            if progress is not None:
                progress(n, len(keys) - 1)
        return self._finish(log, keys, graph, started)

    def _start(self, log: Log, rng: np.random.Generator) -> tuple[np.ndarray, np.ndarray]:
        """Key steps (K,), wheel odometry between key scans (K - 1, 3); the per-run state."""
        cfg = self.config
        self._lattice = (rng.uniform(0.0, 1.0, 2) if cfg.submap_lattice == "seeded"
                         else np.zeros(2))
        keys = frontend.select_key_scans(log.odometry, cfg.key_distance, cfg.key_rotation)
        dead_reckoning = se2.chain(np.zeros(3), log.odometry)
        wheel = se2.between(dead_reckoning[keys[:-1]], dead_reckoning[keys[1:]])
        self._points = frontend.key_scan_points(log.scans, keys)
        self._keys, self._scans = keys, log.scans
        self._travelled = np.concatenate([[0.0], np.cumsum(np.hypot(*wheel[:, :2].T))])
        self._diag: dict[str, Any] = {
            "loops_proposed": 0, "loops": [], "loop_verdicts": dict.fromkeys(VERDICTS, 0),
            "loops_injected": 0, "odometry_fallbacks": 0, "odometry_retries": 0,
            "odometry_velocity_starts": 0,
            "wheel_edges_gated": 0, "wheel_scale": 1.0,
            "submap_lattice": self._lattice.tolist()}
        self._wheel_ratios: list[float] = []
        return keys, wheel

    def _finish(self, log: Log, keys: np.ndarray, graph: GrowingGraph, started: float) -> Estimate:
        """Final optimisation, the pose of every step, diagnostics."""
        figures = graph.finish()
        # Re-anchor rigidly: node 0 exactly at the initial pose (the prior holds it to ~1e-9).
        key_poses = se2.compose(log.initial_pose,
                                se2.between(graph.poses[0], graph.poses[: graph.n]))
        cfg = self.config
        poses = frontend.interpolate_trajectory(log.odometry, keys, key_poses,
                                               cfg.interpolation in ("blend", "match"))
        diag = self._diag
        if cfg.interpolation == "match":
            poses, diag["scans_refined"] = refine.refine_between_keys(
                log.scans, keys, self._points, key_poses, poses, cfg.refine_matcher,
                cfg.refine_neighbours, cfg.odometry_min_score, cfg.refine_retry_score,
                self._lattice)
        diag.update(figures, key_nodes=int(len(keys)), key_steps=keys.tolist(),
                    loops_accepted=len(diag["loops"]), optimizations=graph.optimizations,
                    seconds=time.perf_counter() - started, config=self.config.model_dump())
        logger.info("gtsam-pose-graph: %d key nodes, %d/%d loops, %.1f s", len(keys),
                    diag["loops_accepted"], diag["loops_proposed"], diag["seconds"])
        self._points = self._keys = self._scans = self._travelled = self._lattice = None
        self._wheel_ratios = []
        return Estimate(trajectory=Trajectory(log.stamps, poses), diagnostics=diag,
                        pose_graph=_result_graph(graph, keys, key_poses, log.metadata.name))

    def _add_key_node(self, graph: GrowingGraph, n: int, wheel: np.ndarray) -> None:
        """Node ``n``: odometry edges from ``n - 1``, loop edges, then the graph update."""
        edges = self._odometry_edges(graph, n, wheel)
        graph.add_node(se2.compose(graph.poses[n - 1], edges[0][0]))
        for measurement, information in edges:
            graph.add_edge(n - 1, n, measurement, information, "odometry")
        self._close_loops(graph, n)
        for i, j, z, info in self.injected_loops:
            if j == n:
                info = (self._information(np.zeros((3, 3))) if info is None
                        else np.asarray(info, dtype=float))
                graph.add_edge(int(i), n, np.asarray(z, dtype=float), info, "loop")
                self._diag["loops_injected"] += 1
        graph.update()

    def _submap(self, graph: GrowingGraph, members: np.ndarray, frame: int,
                voxel: float) -> np.ndarray:
        """Points (M, 2) of the key scans ``members`` in the frame of node ``frame`` at the
        current estimate, downsampled on this run's voxel lattice (:func:`frontend.submap`)."""
        return frontend.submap(self._points, graph.poses, members, graph.poses[frame], voxel,
                               self._lattice)

    def _odometry_edges(self, graph: GrowingGraph, n: int, wheel: np.ndarray
                        ) -> list[tuple[np.ndarray, np.ndarray]]:
        """Edges ``(measurement (3,), information (3, 3))`` from node ``n - 1`` to ``n``: the
        match against the submap of earlier key scans, and the wheel odometry (gated)."""
        cfg = self.config
        members = frontend.submap_members(self._travelled, n, cfg.submap_scans,
                                          cfg.submap_history, cfg.submap_history_step)
        reference = self._submap(graph, members, n - 1, cfg.odometry_matcher.resolution)
        velocity = se2.between(graph.poses[n - 2], graph.poses[n - 1]) if n >= 2 else None
        match, covariance = self._consecutive_match(reference, self._points[n], wheel, velocity)
        wheel_information = matching.diagonal_information(cfg.wheel_sigma_xy,
                                                          cfg.wheel_sigma_theta)
        matched = match.ok and match.score >= cfg.odometry_min_score
        if matched:
            self._record_wheel_ratio(wheel, match.pose)
        scaled = self._scaled_wheel(wheel)
        if not matched:
            self._diag["odometry_fallbacks"] += 1
            return [(scaled, wheel_information)]
        information = self._information(covariance)
        edges = [(match.pose, information)]
        if cfg.wheel_edges == "always":
            both = np.linalg.inv(information) + np.linalg.inv(wheel_information)
            miss = se2.between(match.pose, wheel)
            if miss @ np.linalg.solve(both, miss) <= cfg.wheel_gate:
                edges.append((scaled, wheel_information))
            else:
                self._diag["wheel_edges_gated"] += 1
        return edges

    def _record_wheel_ratio(self, wheel: np.ndarray, match: np.ndarray) -> None:
        """Note matched over wheel travel of one key step (both (3,)), a sample of the wheel
        scale, if the wheels moved at least :data:`WHEEL_SCALE_MIN_TRAVEL`."""
        travel = float(np.hypot(wheel[0], wheel[1]))
        if self.config.wheel_scale_window > 0 and travel >= WHEEL_SCALE_MIN_TRAVEL:
            self._wheel_ratios.append(float(np.hypot(match[0], match[1])) / travel)

    def _scaled_wheel(self, wheel: np.ndarray) -> np.ndarray:
        """The wheel-odometry step (3,) with its translation scaled by the median of the last
        ``wheel_scale_window`` samples of :meth:`_record_wheel_ratio` (an online calibration
        of the wheel scale); the raw step until :data:`WHEEL_SCALE_MIN_SAMPLES` are in."""
        if len(self._wheel_ratios) < WHEEL_SCALE_MIN_SAMPLES:
            return wheel
        scale = float(np.median(self._wheel_ratios[-self.config.wheel_scale_window:]))
        self._diag["wheel_scale"] = scale
        return np.array([scale * wheel[0], scale * wheel[1], wheel[2]])

    def _consecutive_match(self, reference: np.ndarray, query: np.ndarray, wheel: np.ndarray,
                           velocity: np.ndarray | None = None) -> tuple[MatchResult, np.ndarray]:
        """Match from the wheel odometry (3,), then from other starts, each kept only if
        :meth:`_replaces` the match so far: the previous key step ``velocity`` (3,) on the
        estimate (a constant-velocity guess), where it lies outside half the window round the
        wheel odometry; and, where the match so far lands near its window's edge or scores
        low, a wide two-stage search from the wheel odometry (``odometry_retry``, then the
        ``loop_matcher`` window on the ``odometry_matcher`` field)."""
        cfg, window, matcher = self.config, self.config.odometry_matcher, self._matcher
        match, covariance = matcher.match(reference, query, wheel, window)
        start = wheel
        if (cfg.odometry_velocity_start and velocity is not None and np.any(
                np.abs(se2.between(wheel, velocity)) > 0.5 * matching.half_widths(window))):
            moving, moving_covariance = matcher.match(reference, query, velocity, window)
            if self._replaces(moving, match, start, wheel):
                self._diag["odometry_velocity_starts"] += 1
                match, covariance, start = moving, moving_covariance, velocity
        if (match.ok and match.score >= cfg.odometry_retry_score
                and not self._on_window_edge(start, match)):
            return match, covariance
        self._diag["odometry_retries"] += 1
        coarse, _ = matcher.search(reference, query, wheel, cfg.odometry_retry)
        if not coarse.ok:
            return match, covariance
        # The fine stage in the loop matcher's window, on the consecutive matcher's field,
        # so that its score compares with the match it may replace.
        fine = cfg.loop_matcher.model_copy(update={"resolution": window.resolution,
                                                   "sigma": window.sigma})
        retry, retry_covariance = matcher.match(reference, query, coarse.pose, fine)
        if self._replaces(retry, match, start, wheel):
            return retry, retry_covariance
        return match, covariance

    def _replaces(self, candidate: MatchResult, current: MatchResult, start: np.ndarray,
                  wheel: np.ndarray) -> bool:
        """Whether a consecutive match from another start beats the ``current`` one (from
        ``start`` (3,)): it succeeded where that failed; or it is another optimum (over
        :data:`SAME_MATCH_XY` or :data:`SAME_MATCH_THETA` away; the same one keeps the
        current match), has the higher log-posterior under a wide prior round the ``wheel``
        odometry (3,) (half the ``odometry_retry`` window), and scores at least
        ``odometry_start_margin`` higher unless ``current`` sits on its window's edge."""
        cfg, matcher = self.config, self._matcher
        if not candidate.ok or not current.ok:
            return candidate.ok
        apart = np.abs(se2.between(current.pose, candidate.pose))
        if apart[2] <= SAME_MATCH_THETA and np.hypot(apart[0], apart[1]) <= SAME_MATCH_XY:
            return False
        spread = 0.5 * matching.half_widths(cfg.odometry_retry)
        if matcher.log_posterior(candidate, wheel, spread) <= matcher.log_posterior(
                current, wheel, spread):
            return False
        return (self._on_window_edge(start, current)
                or candidate.score >= current.score + cfg.odometry_start_margin)

    def _on_window_edge(self, start: np.ndarray, match: MatchResult) -> bool:
        """Whether a consecutive match from ``start`` (3,) lies beyond ``odometry_retry_border``
        of the ``odometry_matcher`` window in some axis (an edge, not an optimum)."""
        cfg = self.config
        offset = np.abs(se2.between(start, match.pose))
        return bool(np.any(offset > cfg.odometry_retry_border
                           * matching.half_widths(cfg.odometry_matcher)))

    def _close_loops(self, graph: GrowingGraph, n: int) -> None:
        """Match node ``n`` against the submaps of its loop candidates; add accepted loops."""
        cfg = self.config
        # The loops the latest optimisation left out do not shorten the search either.
        kept = graph.kept_edges()
        edges = np.asarray(graph.edges).reshape(-1, 2)[kept]
        lengths = np.abs(self._travelled[edges[:, 1]] - self._travelled[edges[:, 0]])
        is_loop = (np.asarray(graph.kinds) == "loop")[kept]
        # Candidates: within the radius plus the window that the shortest path (an upper
        # bound of the effective resistance) allows.
        apart = frontend.graph_distances(graph.n, edges, np.where(is_loop, 0.0, lengths), n)
        candidates = frontend.loop_candidates(
            graph.poses[: n + 1], n, cfg.loop_radius + self._window(apart)[0],
            cfg.loop_min_gap, cfg.loop_candidates, 2 * cfg.loop_submap_half)
        lengths[is_loop] = frontend.LOOP_EDGE_LENGTH
        for i in candidates.tolist():
            self._diag["loops_proposed"] += 1
            window = self._window(frontend.effective_resistance(graph.n, edges, lengths, i, n))
            verdict, match, covariance = self._loop_match(graph, i, n, np.asarray(window))
            self._diag["loop_verdicts"][verdict] += 1
            if verdict == "accepted":
                graph.add_edge(i, n, match.pose, self._information(covariance), "loop")
                self._diag["loops"].append([i, n, round(float(match.score), 4)])

    def _window(self, apart: np.ndarray | float) -> tuple[Any, Any]:
        """Loop search half-widths ``(xy m, theta rad)`` for nodes ``apart`` metres apart."""
        cfg, base = self.config, self.config.loop_search
        return (np.minimum(base.window_xy + cfg.loop_window_growth * apart,
                           cfg.loop_max_window_xy),
                np.minimum(base.window_theta + cfg.loop_window_theta_growth * apart,
                           cfg.loop_max_window_theta))

    def _loop_members(self, i: int, n: int) -> np.ndarray:
        """Key nodes of old node ``i``'s submap (none of them near the new node ``n``)."""
        half = self.config.loop_submap_half
        return np.arange(max(0, i - half), min(n - self.config.loop_min_gap // 2, i + half) + 1)

    def _loop_match(self, graph: GrowingGraph, i: int, n: int, window: np.ndarray
                    ) -> tuple[str, MatchResult | None, np.ndarray | None]:
        """Two-stage match of node ``n``'s scan on old node ``i``'s submap and its checks.

        Returns the verdict (:data:`VERDICTS`), the match and its covariance (None unless
        accepted).
        """
        cfg, matcher, query = self.config, self._matcher, self._points[n]
        reference = self._submap(graph, self._loop_members(i, n), i, cfg.loop_matcher.resolution)
        guess = se2.between(graph.poses[i], graph.poses[n])
        search = cfg.loop_search.model_copy(
            update={"window_xy": float(window[0]), "window_theta": float(window[1])})
        coarse, coarse_matcher = matcher.search(reference, query, guess, search)
        if not coarse.ok:
            return "search", None, None
        if np.any(np.abs(se2.between(guess, coarse.pose)) > cfg.loop_border * window[[0, 0, 1]]):
            return "border", None, None
        match, covariance = matcher.match(reference, query, coarse.pose, cfg.loop_matcher)
        local, local_covariance = matcher.match(reference, query, guess, cfg.loop_matcher)
        spread = 0.5 * window[[0, 0, 1]]
        if matcher.log_posterior(local, guess, spread) >= matcher.log_posterior(match, guess,
                                                                                spread):
            match, covariance = local, local_covariance
        if not match.ok or match.score < cfg.loop_min_score:
            return "score", None, None
        wide = matcher.wide_covariance(coarse_matcher, query, match.pose, window)
        if np.sqrt(np.linalg.eigvalsh(wide[:2, :2])[-1]) > cfg.loop_max_ambiguity:
            return "ambiguous", None, None
        if cfg.loop_verify and not self._reverse_agrees(graph, i, n, match):
            return "reverse", None, None
        if not self._free_space_agrees(graph, i, n, match, guess):
            return "free_space", None, None
        return "accepted", match, covariance + wide

    def _reverse_agrees(self, graph: GrowingGraph, i: int, n: int, match: MatchResult) -> bool:
        """The old key scan ``i`` on the submap of node ``n``'s recent key scans lands on the
        inverse of the loop pose, with a good score."""
        cfg = self.config
        members = np.arange(max(0, n - cfg.submap_scans), n + 1)
        reference = self._submap(graph, members, n, cfg.loop_matcher.resolution)
        expected = se2.inverse(match.pose)
        back, _ = self._matcher.search(reference, self._points[i], expected, cfg.loop_matcher)
        miss = se2.between(expected, back.pose)
        return bool(back.ok and back.score >= cfg.loop_min_score
                    and np.hypot(miss[0], miss[1]) <= cfg.loop_verify_xy
                    and abs(miss[2]) <= cfg.loop_verify_theta)

    def _free_space_agrees(self, graph: GrowingGraph, i: int, n: int, match: MatchResult,
                           guess: np.ndarray) -> bool:
        """A loop that moves node ``n`` off the estimate must not put its hits into the free
        space of old node ``i``'s submap (:func:`matching.free_space_violation`)."""
        cfg = self.config
        correction = se2.between(guess, match.pose)
        if (np.hypot(correction[0], correction[1]) <= cfg.loop_free_space_xy
                and abs(correction[2]) <= cfg.loop_free_space_theta):
            return True
        members = self._loop_members(i, n)
        scans = Scans(self._scans.ranges[self._keys[members]], self._scans.angles,
                      self._scans.max_range)
        violation = matching.free_space_violation(
            scans, se2.between(graph.poses[i], graph.poses[members]), self._points[n],
            match.pose, FREE_SPACE_RESOLUTION, cfg.loop_matcher.max_range)
        return violation <= cfg.loop_max_violation

    def _information(self, covariance: np.ndarray) -> np.ndarray:
        cfg = self.config
        return matching.match_information(covariance, cfg.min_sigma_xy, cfg.min_sigma_theta)


def _result_graph(graph: GrowingGraph, keys: np.ndarray, key_poses: np.ndarray,
                  name: str) -> PoseGraph:
    """The final graph for export: vertex ids are the key nodes' log steps."""
    problem = graph.problem()
    return PoseGraph(ids=keys, poses=key_poses, edges=keys[problem.edges],
                     measurements=problem.measurements, information=problem.information,
                     name=name)
