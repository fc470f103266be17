"""Settings of the ``gtsam-pose-graph`` backend: :class:`GtsamPoseGraphConfig`.

Four groups: key scans and output, the odometry edges (scan matching and wheel odometry),
the noise of matched edges, the loop closures and their checks, and the optimiser. The scan
matcher (Olson, "Real-time correlative scan matching", ICRA 2009, then point-to-line ICP)
appears as four :class:`~toolkit.scanmatch.ScanMatchConfig`: consecutive matching, its wide
retry, the coarse loop search and the fine loop match. The defaults were chosen on the six
shared CARMEN logs (ATE against their corrected poses) and the simulated office loop.
"""

from __future__ import annotations

from typing import Any, Literal

from pydantic import Field, model_validator

from backends.gtsam_pose_graph.optimizer import Robust
from toolkit.backend import BackendConfig
from toolkit.scanmatch import ScanMatchConfig


def _odometry_matcher() -> ScanMatchConfig:
    return ScanMatchConfig(sigma=0.1, window_xy=0.4, window_theta=0.35, max_range=30.0)


def _refine_matcher() -> ScanMatchConfig:
    return ScanMatchConfig(window_xy=0.15, window_theta=0.35, max_range=30.0)


def _odometry_retry() -> ScanMatchConfig:
    return ScanMatchConfig(resolution=0.1, sigma=0.1, window_xy=1.2, window_theta=0.6,
                           coarse_factor=8, icp="none", max_range=30.0)


def _loop_search() -> ScanMatchConfig:
    return ScanMatchConfig(resolution=0.1, sigma=0.1, window_xy=0.5, window_theta=0.15,
                           coarse_factor=8, icp="none", max_range=30.0)


def _loop_matcher() -> ScanMatchConfig:
    return ScanMatchConfig(window_xy=0.2, window_theta=0.05, max_range=30.0)


class GtsamPoseGraphConfig(BackendConfig):
    """A pose graph over key scans, edges from scan matching, optimised by gtsam."""

    # Key scans.
    key_distance: float = Field(
        0.3, gt=0,
        description="A scan becomes a key scan (a graph node) once the wheel odometry has "
        "travelled this far since the last key scan, m.")
    key_rotation: float = Field(
        0.3, gt=0,
        description="... or turned this much since the last key scan, rad.")
    interpolation: Literal["odometry", "blend", "match"] = Field(
        "match",
        description="Pose of a scan between key scans: 'odometry', the last key pose composed "
        "with the wheel odometry since it; 'blend', the same with the mismatch at the next key "
        "pose spread linearly over the steps in between (no jump at the key; on freiburg-079, "
        "0.3 m keys, ATE 0.087 instead of 0.095 m; identical where every scan is a key); "
        "'match' (the default), 'blend' and then each such scan matched against the "
        "optimised key scans round it (refine.py, refine_matcher; freiburg-079 0.0835 m "
        "against 0.087 m with 'blend').")
    refine_matcher: ScanMatchConfig = Field(
        default_factory=_refine_matcher,
        description="Matcher of interpolation 'match', started from the blended pose. Its "
        "heading window (0.35 rad, as the odometry matcher's) covers the turns the wheels miss "
        "between keys: on freiburg-079 the laser and the reference turn 18.5 degrees over "
        "scans 800-810 that the wheels do not; with 0.06 rad those scans kept the wheels' "
        "heading (ATE 0.0782 m, heading 1.95 degrees RMS, against 0.0761 m and 1.02).")
    refine_retry_score: float | None = Field(
        0.75, ge=0, le=1,
        description="Interpolation 'match': a scan whose match from the blended pose fails or "
        "scores below this is matched again from the scan before it and from the straight "
        "line between its two key poses, and the best match kept (refine.py); None: the "
        "blended pose alone (freiburg-079 0.0803 m with retries against 0.0835 m without, "
        "session 10).")
    refine_neighbours: int = Field(
        2, ge=1, description="Interpolation 'match': key scans on either side of a scan's "
        "interval that make up its submap.")
    # Odometry edges: key scan against the submap of the previous key scans.
    submap_scans: int = Field(
        10, ge=1,
        description="Previous key scans whose points, in the frame of the last key scan, form "
        "the reference of the consecutive match (1 = scan to scan).")
    submap_history: float = Field(
        60.0, ge=0,
        description="The submap also holds one key scan every submap_history_step metres of "
        "travel over this many metres before the recent ones: structure seen long ago (far "
        "walls of an open hall) holds the heading where there are no loops, m.")
    submap_history_step: float = Field(
        5.0, gt=0, description="See submap_history, m.")
    submap_lattice: Literal["seeded", "fixed"] = Field(
        "seeded",
        description="Where the voxel lattice that downsamples every submap lies: 'seeded' "
        "draws its offset (a fraction of a cell in x and y, once per run) from the run's "
        "random generator, so that the seeds sample how far the result moves when other "
        "points share a voxel (edmonton 0.126-0.351 m over six offsets, session 18); "
        "'fixed', a corner at the submap frame's origin, the same run for every seed.")
    odometry_matcher: ScanMatchConfig = Field(
        default_factory=_odometry_matcher,
        description="Matcher of a new key scan against that submap, started from the wheel "
        "odometry; its window must cover the odometry error between key scans (up to 0.25 "
        "rad on intel and aces).")
    odometry_min_score: float = Field(
        0.25, ge=0, le=1,
        description="A consecutive match scoring below this (or not ok) gives no matched "
        "edge: the wheel-odometry edge alone then ties the two nodes.")
    wheel_edges: Literal["always", "fallback"] = Field(
        "always",
        description="'always': every pair of consecutive key nodes also gets a wheel-odometry "
        "edge, which carries the motion along a corridor where the match cannot; "
        "'fallback': only where the match failed.")
    wheel_gate: float = Field(
        16.0, gt=0,
        description="A wheel-odometry edge is left out where it disagrees with the match by "
        "more than this chi-square (3 dof; 16.3 is the 99.9 % point): slipping wheels.")
    odometry_retry: ScanMatchConfig = Field(
        default_factory=_odometry_retry,
        description="Where the consecutive match lands beyond odometry_retry_border of its "
        "window or scores below odometry_retry_score, this wide coarse search (then the "
        "loop_matcher's fine match) is tried from the wheel odometry too, and kept as "
        "odometry_start_margin says: the wheel odometry of freiburg-079 is off by 0.6 m at "
        "places.")
    odometry_velocity_start: bool = Field(
        True,
        description="Where the previous key step on the estimate (a constant-velocity guess) "
        "lies outside half the odometry_matcher window round the wheel odometry, the match is "
        "also started from it (kept as odometry_start_margin says): where the robot backs up "
        "while the wheel odometry counts forward (freiburg-079 steps 1397-1400), the match "
        "from the wheel odometry lands on a wrong optimum 0.58 m off, and the one from the "
        "previous step on the right one (score 0.76 against 0.53). False: the wheel odometry "
        "alone (session 10).")
    odometry_start_margin: float = Field(
        0.1, ge=0, le=1,
        description="A consecutive match from another start (odometry_velocity_start, "
        "odometry_retry) that lands on another optimum (over 5 cm or 0.02 rad away) replaces "
        "the match so far only if it also scores at least this much higher, unless that "
        "match failed or sits on its window's edge. The right replacements on freiburg-079 "
        "gain 0.23-0.55 (one retry gained 0.06 and is refused now, 5 cm worse); wrong ones "
        "gain little: fhw step 110, the wide retry 0.41 against 0.34, 1.2 m off along a "
        "corridor; aces, the previous step 0.68 against 0.66, 0.30 m off. 0: the higher "
        "log-posterior, session 10's retry rule, except that the same optimum keeps the "
        "first match.")
    odometry_retry_border: float = Field(
        0.75, gt=0, le=1, description="See odometry_retry; a fraction of the window.")
    odometry_retry_score: float = Field(
        0.35, ge=0, le=1, description="See odometry_retry.")
    wheel_scale_window: int = Field(
        100, ge=0,
        description="Wheel-odometry edges have their translation scaled by the median ratio "
        "of matched to wheel travel over the last this many key-to-key steps (once 20 are "
        "in): an online calibration of the wheel scale, a one-parameter form of estimating "
        "odometry parameters in the graph (Kummerle et al., 'Simultaneous calibration, "
        "localization, and mapping', IROS 2011). The wheel odometry of fhw runs 1.1 % short "
        "of its reference, intel's 4 % long; 0: the raw wheel odometry (fhw 0.242, intel "
        "0.081, edmonton 0.148 m; with 100: 0.233, 0.0695, 0.146; session 10).")
    wheel_sigma_xy: float = Field(
        0.1, gt=0,
        description="Standard deviation of a wheel-odometry edge in x and y, m (the key-to-key "
        "wheel error on the shared logs: median 0.05, 95th percentile 0.13 m).")
    wheel_sigma_theta: float = Field(
        0.1, gt=0,
        description="Standard deviation of a wheel-odometry edge in theta, rad (95th "
        "percentile of the key-to-key error: 3.6-7 degrees).")
    # Noise of the matched edges.
    covariance_points: float = Field(
        30.0, gt=0,
        description="Effective number of independent points in the match covariance: "
        "candidates round the match are weighted (s / s_best) ** covariance_points "
        "(Olson 2009 eq. 14 uses the number of points, far too confident; "
        "matching.score_covariance). 30 gives chi-square medians near 1 per dof for the "
        "consecutive matches of aces against its reference increments.")
    covariance_extent_xy: float = Field(
        0.4, gt=0, description="Half-width in x and y of the covariance lattice, m.")
    covariance_extent_theta: float = Field(
        0.15, gt=0, description="Half-width in theta of the covariance lattice, rad.")
    min_sigma_xy: float = Field(
        0.02, gt=0, description="Added (in quadrature) to every matched edge in x and y, m.")
    min_sigma_theta: float = Field(
        0.005, gt=0, description="Added (in quadrature) to every matched edge in theta, rad.")
    # Loop closures.
    loop_radius: float = Field(
        3.0, gt=0,
        description="Old key nodes within this distance plus their search window of the new "
        "node (on the current estimate) are loop candidates, m.")
    loop_min_gap: int = Field(
        20, ge=2, description="... if they are at least this many key nodes older.")
    loop_candidates: int = Field(
        2, ge=0,
        description="At most this many candidates are matched per new key node, nearest first, "
        "each more than 2 loop_submap_half nodes from those already picked (0: no loops).")
    loop_submap_half: int = Field(
        3, ge=0,
        description="An old node's submap holds its key scan and this many neighbours on each "
        "side, in the old node's frame.")
    loop_search: ScanMatchConfig = Field(
        default_factory=_loop_search,
        description="First stage of a loop match: a coarse correlative search (no ICP) round "
        "the current estimate; its window_xy / window_theta are the smallest window, widened "
        "with the travel that separates the two nodes in the graph (loop_window_growth).")
    loop_window_growth: float = Field(
        0.03, ge=0,
        description="The search window grows by this many metres in x and y per metre of "
        "travel between the two nodes: their effective resistance in the graph, odometry "
        "edges counting their travel, loops frontend.LOOP_EDGE_LENGTH (candidates are picked "
        "on the shortest path, its upper bound). 0.03: the drift of the scan-matched odometry "
        "before the first loop of aces and fhw, 6-8 m after 250 m.")
    loop_window_theta_growth: float = Field(
        0.004, ge=0,
        description="... and by this many radians in theta per metre, rad/m.")
    loop_max_window_xy: float = Field(
        8.0, gt=0, description="Widest loop search window in x and y (half-width), m.")
    loop_max_window_theta: float = Field(
        0.6, gt=0, description="Widest loop search window in theta (half-width), rad.")
    loop_matcher: ScanMatchConfig = Field(
        default_factory=_loop_matcher,
        description="Second stage: the fine match (with ICP) round the first stage's pose.")
    loop_min_score: float = Field(
        0.5, ge=0, le=1,
        description="A loop match is accepted only if its fine score is at least this.")
    loop_border: float = Field(
        0.9, gt=0, le=1,
        description="... and the first stage's pose lies within this fraction of its window in "
        "x, y and theta (a best match on the window's edge is the edge of a wider basin).")
    loop_max_ambiguity: float = Field(
        0.3, gt=0,
        description="A loop is refused if, over its whole search window, the score leaves its "
        "position this uncertain (largest standard deviation in x-y of the window-wide "
        "covariance, matching.GraphMatcher.wide_covariance), m: along a featureless corridor "
        "a wide search cannot tell where it is. The covariance is added to the loop's.")
    loop_verify: bool = Field(
        True,
        description="Check a loop by the reverse match: the old key scan against the new "
        "node's submap, from the inverted loop pose, must land within loop_verify_xy / "
        "loop_verify_theta of it and score at least loop_min_score.")
    loop_verify_xy: float = Field(0.1, gt=0, description="Reverse-match tolerance, m.")
    loop_verify_theta: float = Field(0.03, gt=0, description="Reverse-match tolerance, rad.")
    loop_free_space_xy: float = Field(
        0.25, ge=0,
        description="A loop that moves the new node farther than this from the current "
        "estimate must also pass the free-space check (matching.free_space_violation), m.")
    loop_free_space_theta: float = Field(
        0.05, ge=0, description="... or turns it more than this, rad.")
    loop_max_violation: float = Field(
        0.1, ge=0, le=1,
        description="Most query hits (fraction) allowed where the old submap's beams saw free "
        "space. True loops on the shared logs: 99th percentile 0.11-0.17 (aces has the most, "
        "glass and people); the false ones on the simulated office loop: 0.11-0.18.")
    robust: Robust | None = Field(
        None,
        description="Robust loss on the loop edges, so that a false loop does not wreck the "
        "graph (Agarwal et al., 'Robust map optimization using dynamic covariance scaling', "
        "ICRA 2013; Sunderhauf & Protzel, IROS 2012, for the problem). 'dcs' is Agarwal et "
        "al.'s dynamic covariance scaling, each loop's information scaled by "
        "min(1, 2 phi / (phi + chi2)) squared (gtsam's mEstimator.DCS). With the paper's phi "
        "= 1 it scales down true loops too (fhw 0.518 m against Cauchy's 0.163); with phi = "
        "10 or 100 it is level with Cauchy (session 16). 'gnc' is graduated non-convexity "
        "with the truncated least-squares loss (Yang, Antonante, Tzoumas & Carlone, RA-L "
        "2020; gtsam's GncLMOptimizer, LM only): a loop is kept at full weight or dropped, "
        "by whether its residual is under robust_k sigma. None (the default) picks 'gnc' "
        "under optimizer: lm and 'cauchy' under isam2, which takes M-estimators only.")
    robust_k: float | None = Field(
        None, gt=0,
        description="Its threshold: Huber and Cauchy in sigma, None giving gtsam's 95 "
        "%-efficiency value (1.345, 2.3849); DCS its phi in chi-square units, None giving "
        "the paper's 1; GNC the residual in sigma beyond which a loop is an outlier, None "
        "giving 3.368 (the 99 % chi-square quantile for 3 dof, 11.34, square-rooted).")
    suspect_robust_k: float | None = Field(
        None, gt=0,
        description="robust: gnc only; None (the default) turns it off. Before each "
        "optimisation a first GNC runs with this threshold, sigma. A loop it calls an outlier "
        "that no other loop supports (frontend.supported_loops: within loop_support_nodes of "
        "both ends, the cycle within loop_verify_xy and loop_verify_theta) is left out of "
        "that optimisation and of the loop search's windows, and judged again at the next. "
        "The edges' covariances are 2.5-4 times too wide (a-posteriori variance factor "
        "0.07-0.16 on the shared logs), so 1.0 is about the 99 % point of the actual spread. "
        "With 1.0 a loop 0.5 m off on aces, or 1 m off on the simulated office loop, is "
        "dropped, which robust_k's 3.368 keeps (session 22).")
    loop_support_nodes: int = Field(
        5, ge=1,
        description="Two loops support each other (suspect_robust_k) when their ends are at "
        "most this many key nodes apart at both ends.")
    # Optimisation.
    optimizer: Literal["lm", "isam2"] = Field(
        "lm",
        description="'lm': batch Levenberg-Marquardt at the end (and every optimize_every "
        "accepted loops); 'isam2': gtsam's iSAM2 updated at every key node (Kaess et al., "
        "IJRR 2012). Equal on five shared logs within a few cm; iSAM2 is about 10 % faster "
        "but feeds the wheel-fused estimate back into the submaps, which cost it edmonton "
        "(no loops: 0.48 against LM's 0.15 m).")
    optimize_every: int = Field(
        1, ge=0,
        description="LM only: re-optimise the graph after this many accepted loops, so that "
        "the loop search runs on a corrected estimate (0: only at the end).")
    isam2_extra_updates: int = Field(
        1, ge=0,
        description="iSAM2 only: extra relinearisation steps after a node that closed a loop.")
    relinearize_threshold: float = Field(
        0.01, gt=0, description="iSAM2 only: relinearise variables that moved this much, m/rad.")

    @model_validator(mode="before")
    @classmethod
    def _robust_by_optimizer(cls, data: Any) -> Any:
        if isinstance(data, dict) and data.get("robust") is None:
            data = {**data, "robust": "cauchy" if data.get("optimizer") == "isam2" else "gnc"}
        return data

    @model_validator(mode="after")
    def _gnc_needs_lm(self) -> "GtsamPoseGraphConfig":
        if self.robust == "gnc" and self.optimizer != "lm":
            raise ValueError("robust: gnc needs optimizer: lm (graduated non-convexity "
                             "re-solves the whole graph; iSAM2 takes an M-estimator)")
        if self.suspect_robust_k is not None and self.robust != "gnc":
            raise ValueError("suspect_robust_k needs robust: gnc (it is a first GNC pass)")
        return self
