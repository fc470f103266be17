"""scripts/edge_oracle.py: edge kinds as the pose graph adds them, and the swap variants."""

from __future__ import annotations

import importlib.util
from pathlib import Path

import numpy as np
import pytest

from toolkit import se2
from toolkit.types import PoseGraph, Trajectory

pytest.importorskip("gtsam")

SCRIPT = Path(__file__).resolve().parents[1] / "scripts" / "edge_oracle.py"
MATCH_SCALE = 0.97


def _oracle():
    spec = importlib.util.spec_from_file_location("edge_oracle", SCRIPT)
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def _circle_run() -> tuple[PoseGraph, Trajectory]:
    """A circle of 32 log steps (0.25 m and 11.25 degrees each) with key scans at the even
    steps: matches 3 % short and confident, wheel edges exact and loose, one exact loop from
    the last key (back at the start) to the first; the key step from log step 8 to 10 has its
    wheel edge only, as after a failed match."""
    ids = np.arange(0, 33, 2)
    truth = se2.chain(np.zeros(3), np.tile([0.25, 0.0, 2 * np.pi / 32], (32, 1)))
    stamps = np.arange(len(truth), dtype=float)
    edges, measurements, information = [], [], []
    match_info, wheel_info = np.diag([1e4, 1e4, 1e5]), np.diag([10.0, 10.0, 100.0])
    for a, b in zip(ids[:-1], ids[1:]):
        motion = se2.between(truth[a], truth[b])
        if a != 8:
            edges.append((a, b))
            measurements.append(motion * [MATCH_SCALE, MATCH_SCALE, 1.0])
            information.append(match_info)
        edges.append((a, b))
        measurements.append(motion)
        information.append(wheel_info)
    edges.append((ids[-1], ids[0]))
    measurements.append(se2.between(truth[ids[-1]], truth[ids[0]]))
    information.append(np.diag([1e4, 1e4, 1e5]))
    graph = PoseGraph(ids, truth[ids], np.array(edges), np.array(measurements),
                      np.array(information))
    return graph, Trajectory(stamps, truth)


def test_edge_kinds_follow_the_order_the_backend_adds_them():
    oracle = _oracle()
    graph, _ = _circle_run()
    kinds = oracle.edge_kinds(graph)
    assert kinds[-1] == "loop"
    assert (kinds == "loop").sum() == 1
    assert (kinds == "match").sum() == 16  # one per key step, the wheel-only one included
    assert (kinds == "wheel").sum() == 15
    lone = np.flatnonzero((graph.edges[:, 0] == 8) & (graph.edges[:, 1] == 10))
    assert kinds[lone].tolist() == ["match"]


def test_swapping_the_short_matches_for_the_truth_removes_the_error():
    oracle = _oracle()
    graph, reference = _circle_run()
    found = oracle.variants(graph, reference, motions=reference, scales=[1 / MATCH_SCALE])
    assert found["re-optimised"] > 0.03  # the loop cannot undo 3 % short matches
    assert found["reference match"] < 1e-4
    assert found["motions match"] < 1e-4
    assert found[f"match x {1 / MATCH_SCALE}"] < 1e-3  # the wheel-only step is scaled too
    assert found["reference wheel"] == pytest.approx(found["re-optimised"], abs=1e-6)
    assert found["reference loop"] == pytest.approx(found["re-optimised"], abs=1e-6)


def test_the_robust_kernel_comes_from_the_run_folder(tmp_path):
    oracle = _oracle()
    assert oracle.run_config(tmp_path).robust == "gnc"  # no config.yaml: the defaults
    (tmp_path / "config.yaml").write_text(
        "backend:\n  name: gtsam-pose-graph\n  params: {robust: huber, robust_k: 2.5}\n")
    config = oracle.run_config(tmp_path)
    assert (config.robust, config.robust_k) == ("huber", 2.5)
