"""Bias of the pose graph's consecutive scan match against submaps at the reference poses.

Usage::

    python scripts/matcher_bias.py --logs edmonton,freiburg-079
    python scripts/matcher_bias.py --logs freiburg-079 --set '{"icp": "none"}'
    python scripts/matcher_bias.py --logs edmonton --both-sides
    python scripts/matcher_bias.py --logs edmonton --reverse
    python scripts/matcher_bias.py --logs edmonton --sector 45
    python scripts/matcher_bias.py --logs freiburg-079 --matcher grid

The key scans are chosen as ``gtsam-pose-graph`` chooses them. Each key scan ``n`` is
matched by its ``odometry_matcher`` (``--set`` changes fields of it) against the submap of
the ``--recent`` key scans before it, placed at their reference poses. ``--both-sides`` adds
the ``--recent`` after it; ``--reverse`` matches key scan ``n - 1`` against the ``--recent``
key scans from ``n`` on, in the frame of ``n``. ``--sector A`` keeps only the query hits
within A degrees of straight ahead (A < 0: at least |A| degrees off it). The guess is the
reference motion plus Gaussian noise (5 cm in x and y, 0.01 rad, seeded). Steps shorter
than 0.2 m are left out. ``--matcher grid`` matches with the ``rbpf`` backend's matcher
instead: the submap's scans go into a one-particle log-odds map with mean hits, and the
filter's hill climb runs from the guess (``RbpfConfig`` defaults, ``--set`` changes its
fields).

One line per log: the number of matches kept, the median and mean ratio of the matched to
the reference motion along the reference direction (below 1: the match falls short), and
the mean heading error per step in degrees. With ``--reverse`` that is the step backwards,
so a bias of the forward step shows with the opposite sign. See docs/gtsam-pose-graph-log.md,
"Session 14" and "Session 15".

The ratio is against the reference's steps, so the reference's own jitter lowers it: on the
simulated office loop, reference poses jittered by 1 / 2 cm give 0.998 / 0.992 for a matcher
that reads 1.000 on the exact poses. It is not a clean measure of a matcher's scale bias.
"""

from __future__ import annotations

import argparse
import json

import numpy as np

from backends.gtsam_pose_graph import frontend
from backends.gtsam_pose_graph.config import GtsamPoseGraphConfig
from backends.rbpf.benchmark import load_log
from backends.rbpf.config import RbpfConfig
from backends.rbpf.filter import scan_beams, scan_model
from backends.rbpf.maps import TileMaps
from toolkit import se2
from toolkit.scanmatch import ScanMatchConfig, ScanMatcher

#: Steps shorter than this have no direction worth measuring along, m.
MIN_STEP = 0.2


def in_sector(points: np.ndarray, sector: float) -> np.ndarray:
    """The hits (M, 2) within ``sector`` degrees of straight ahead; ``sector < 0``: at least
    ``-sector`` degrees off it; 0: all of them."""
    if sector == 0:
        return points
    off = np.degrees(np.abs(np.arctan2(points[:, 1], points[:, 0])))
    return points[off < sector] if sector > 0 else points[off >= -sector]


def step_errors(name: str, recent: int, both_sides: bool, reverse: bool, matcher: dict,
                rng: np.random.Generator, sector: float = 0.0, kind: str = "point"
                ) -> tuple[np.ndarray, np.ndarray]:
    """Along-track ratios (S,) and heading errors (S,) in radians of one log's key steps."""
    config = GtsamPoseGraphConfig()
    log = load_log(name)
    keys = frontend.select_key_scans(log.odometry, config.key_distance, config.key_rotation)
    reference = log.reference.poses[keys]
    if kind == "point":
        match = point_matcher(log, keys, config.odometry_matcher, matcher)
    else:
        match = grid_matcher(log, keys, matcher)
    ratios, headings = [], []
    for n in range(recent + 1, len(keys) - recent):
        members = np.arange(n - recent, n)
        if both_sides:
            members = np.concatenate([members, np.arange(n + 1, n + recent + 1)])
        frame, query = n - 1, n
        if reverse:
            members, frame, query = np.arange(n, n + recent), n, n - 1
        truth = se2.between(reference[frame], reference[query])
        length = float(np.hypot(truth[0], truth[1]))
        if length < MIN_STEP:
            continue
        guess = truth + rng.normal(0.0, [0.05, 0.05, 0.01])
        pose = match(reference, members, frame, query, guess, sector)
        if pose is not None:
            ratios.append(float(pose[:2] @ truth[:2]) / length**2)
            headings.append(float(se2.wrap_angle(pose[2] - truth[2])))
    return np.array(ratios), np.array(headings)


def point_matcher(log, keys: np.ndarray, base: ScanMatchConfig, fields: dict):
    """``match(poses, members, frame, query, guess, sector)``: the pose (3,) of key scan
    ``query`` in the frame of ``frame`` by the matcher ``base`` (with ``fields`` changed)
    against the ``members`` at ``poses`` (K, 3), or None where it fails."""
    points = frontend.key_scan_points(log.scans, keys)
    config = ScanMatchConfig(**{**base.model_dump(), **fields})

    def match(poses, members, frame, query, guess, sector):
        submap = frontend.submap(points, poses, members, poses[frame], config.resolution)
        result = ScanMatcher(submap, config).match(in_sector(points[query], sector), guess)
        return result.pose if result.ok else None
    return match


def grid_matcher(log, keys: np.ndarray, fields: dict):
    """As :func:`point_matcher`, with the rbpf's map and hill climb (one particle)."""
    config = RbpfConfig(**fields)
    scans = log.scans
    beams = [scan_beams(scans.ranges[int(k)], scans.angles, scans.max_range, config)
             for k in keys]

    def match(poses, members, frame, query, guess, sector):
        maps = TileMaps(1, config.resolution, config.tile_size, config.l_occ, config.l_free,
                        config.l_clamp, hit_means=config.hit_means)
        for m in members:
            maps.integrate(poses[m][None], beams[m][0], beams[m][1])
        model = scan_model(in_sector(beams[query][2], sector), maps, config)
        seed = se2.compose(poses[frame], guess)[None]
        if config.coarse_kernel > 0:
            seed, _, _ = model.hill_climb(seed, 2 * config.match_step_xy,
                                          2 * config.match_step_theta, 2,
                                          kernel=config.coarse_kernel)
        pose, _, _ = model.hill_climb(seed, config.match_step_xy, config.match_step_theta,
                                      config.match_refinements)
        return se2.between(poses[frame], pose[0])
    return match


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--logs", default="edmonton", help="comma-separated shared log names")
    parser.add_argument("--recent", type=int, default=10,
                        help="key scans in the submap before the matched one (and after it)")
    parser.add_argument("--both-sides", action="store_true",
                        help="the submap also holds the key scans after the matched one")
    parser.add_argument("--reverse", action="store_true",
                        help="match each key scan against the key scans after it")
    parser.add_argument("--sector", type=float, default=0.0,
                        help="query hits within this many degrees of straight ahead (< 0: "
                        "at least that far off it)")
    parser.add_argument("--matcher", choices=("point", "grid"), default="point",
                        help="the pose graph's matcher, or the rbpf's map and hill climb")
    parser.add_argument("--set", default="{}",
                        help="JSON object of ScanMatchConfig (grid: RbpfConfig) fields")
    parser.add_argument("--seed", type=int, default=0)
    args = parser.parse_args()
    for name in args.logs.split(","):
        ratios, headings = step_errors(name, args.recent, args.both_sides, args.reverse,
                                       json.loads(args.set), np.random.default_rng(args.seed),
                                       args.sector, args.matcher)
        print(f"{name}: {len(ratios)} steps, along-track ratio median {np.median(ratios):.5f} "
              f"mean {ratios.mean():.5f}, heading error {np.degrees(headings.mean()):+.4f} "
              f"deg per step", flush=True)


if __name__ == "__main__":
    main()
