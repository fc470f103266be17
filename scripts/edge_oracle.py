"""Which edges of a ``gtsam-pose-graph`` result carry its error: swap one kind for the truth.

Usage::

    python scripts/edge_oracle.py results/quickstart/runs/freiburg-079/gtsam-pose-graph/seed-0-*
    python scripts/edge_oracle.py RUN_DIR --motions results/quickstart/runs/freiburg-079/rbpf/seed-0-*

``RUN_DIR`` is one run folder of ``slamkit run``: its ``graph.g2o`` (the final pose graph over
the key scans, vertex ids = log steps) and ``reference.tum``. (A rerun after a config change
leaves a second folder per seed; ``ls -dt`` puts the newest first.) The edges are told apart as the
backend adds them: an edge between key nodes that are not adjacent is a loop; of the edges
between adjacent nodes the first is the scan match and the second, if any, the wheel
odometry (where the match failed, the wheel edge is the only one and counts as the match;
the run's ``odometry_fallbacks`` diagnostic says how often).

The graph is optimised again with the backend's own path (:func:`optimizer.optimize`,
Levenberg-Marquardt, the run's ``robust`` kernel and ``robust_k`` on loops from its
``config.yaml``, the exported information matrices, from the exported poses), once as it is
and once per variant:

- ``reference <kind>``: the measurements of that kind replaced by the reference's relative
  poses (the reference jitters by a few cm, so this is an oracle, not the truth);
- ``motions match`` (with ``--motions``): the matches replaced by the relative poses of
  another run's trajectory between the same scans, e.g. the ``rbpf``'s;
- ``match x s``: the matches' translations scaled by ``s`` (``--scales``).

One line per variant: ATE RMSE (m, SE(2) alignment, :func:`evaluation.ate.ate`) of the key
poses against the reference at the same log steps. See docs/gtsam-pose-graph-log.md,
"Session 17".
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path

import numpy as np
import yaml

from backends.gtsam_pose_graph import optimizer
from backends.gtsam_pose_graph.config import GtsamPoseGraphConfig
from evaluation.ate import ate
from toolkit import se2
from toolkit.io.g2o import read_pose_graph
from toolkit.io.tum import read_tum
from toolkit.types import PoseGraph, Trajectory

KINDS = ("match", "wheel", "loop")


def edge_kinds(graph: PoseGraph) -> np.ndarray:
    """``"match"``, ``"wheel"`` or ``"loop"`` for each edge (E,), as described above.

    Loops are the edges that :func:`optimizer.from_pose_graph` calls loops (and so robustifies).
    """
    odometry = optimizer.from_pose_graph(graph).kinds == "odometry"
    kinds, seen = [], set()
    for (a, b), is_odometry in zip(graph.edges.tolist(), odometry):
        if not is_odometry:
            kinds.append("loop")
        elif (a, b) in seen:
            kinds.append("wheel")
        else:
            kinds.append("match")
            seen.add((a, b))
    return np.array(kinds)


def relative_poses(poses: np.ndarray, edges: np.ndarray) -> np.ndarray:
    """Pose of each edge's ``to`` row of ``poses`` (N, 3) in the frame of its ``from`` row,
    shape (E, 3); ``edges`` (E, 2) are row indices."""
    return se2.between(poses[edges[:, 0]], poses[edges[:, 1]])


def run_config(run_dir: Path) -> GtsamPoseGraphConfig:
    """The backend config of a run folder (its ``config.yaml``; the defaults if absent)."""
    path = run_dir / "config.yaml"
    if not path.exists():
        return GtsamPoseGraphConfig()
    params = (yaml.safe_load(path.read_text()).get("backend") or {}).get("params") or {}
    return GtsamPoseGraphConfig(**params)


def key_ate(graph: PoseGraph, measurements: np.ndarray, reference: Trajectory,
            config: GtsamPoseGraphConfig = GtsamPoseGraphConfig()) -> float:
    """ATE RMSE (m) of the key poses after re-optimising ``graph`` with ``measurements``
    (E, 3) under ``config``'s robust kernel, against the ``reference`` rows at the vertex
    ids (log steps)."""
    swapped = PoseGraph(graph.ids, graph.poses, graph.edges, measurements, graph.information,
                        name=graph.name)
    result = optimizer.optimize(optimizer.from_pose_graph(swapped), robust=config.robust,
                                robust_k=config.robust_k)
    ids = np.asarray(graph.ids)
    order = np.argsort(ids)
    estimate = Trajectory(reference.stamps[ids[order]], result.poses[order])
    truth = Trajectory(reference.stamps[ids[order]], reference.poses[ids[order]])
    return ate(truth, estimate).rmse


def variants(graph: PoseGraph, reference: Trajectory, motions: Trajectory | None,
             scales: list[float], config: GtsamPoseGraphConfig = GtsamPoseGraphConfig()
             ) -> dict[str, float]:
    """ATE of each variant by name (see the module docstring)."""
    kinds = edge_kinds(graph)
    base = graph.measurements

    def swapped(kind: str, replacement: np.ndarray) -> float:
        chosen = np.where((kinds == kind)[:, None], replacement, base)
        return key_ate(graph, chosen, reference, config)

    found = {"re-optimised": key_ate(graph, base, reference, config)}
    truth = relative_poses(reference.poses, graph.edges)
    for kind in KINDS:
        found[f"reference {kind}"] = swapped(kind, truth)
    if motions is not None:
        found["motions match"] = swapped("match", relative_poses(motions.poses, graph.edges))
    for s in scales:
        found[f"match x {s}"] = swapped("match", base * np.array([s, s, 1.0]))
    return found


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("run_dir", type=Path, help="a gtsam-pose-graph run folder")
    parser.add_argument("--motions", type=Path, help="another run folder of the same log")
    parser.add_argument("--scales", default="0.998,1.002,1.004",
                        help="comma-separated scales of the matches' translation")
    args = parser.parse_args()
    graph = read_pose_graph(args.run_dir / "graph.g2o")
    reference = read_tum(args.run_dir / "reference.tum")
    motions = read_tum(args.motions / "trajectory.tum") if args.motions else None
    if motions is not None and len(motions) != len(reference):
        raise SystemExit(f"{args.motions / 'trajectory.tum'}: {len(motions)} poses, "
                         f"the reference has {len(reference)}")
    kinds = edge_kinds(graph)
    counts = {kind: int((kinds == kind).sum()) for kind in KINDS}
    print(f"{args.run_dir}: {len(graph.ids)} key nodes, edges {json.dumps(counts)}")
    scales = [float(s) for s in args.scales.split(",") if s]
    config = run_config(args.run_dir)
    print(f"  robust {config.robust}, robust_k {config.robust_k}")
    for name, value in variants(graph, reference, motions, scales, config).items():
        print(f"  {name:20s} {value:.4f}")


if __name__ == "__main__":
    main()
