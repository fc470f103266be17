"""Tests of the g2o / TORO pose-graph reader and the g2o writer, checked against gtsam."""

from __future__ import annotations

import numpy as np
import pytest

from toolkit import se2
from toolkit.errors import LogFormatError
from toolkit.io import read_pose_graph, write_g2o
from toolkit.io.g2o import TORO_ORDER
from toolkit.types import PoseGraph


def random_graph(n=20, seed=5) -> PoseGraph:
    rng = np.random.default_rng(seed)
    poses = se2.chain(np.zeros(3), np.column_stack(
        [rng.uniform(0.5, 1.0, n - 1), rng.normal(0, 0.1, n - 1), rng.normal(0, 0.5, n - 1)]))
    ids = np.arange(n) * 3 + 1  # ids need not be contiguous
    edges = [(i, i + 1) for i in range(n - 1)] + [(0, n - 1), (n // 2, 2)]
    edges = np.array(edges)
    meas = se2.between(poses[edges[:, 0]], poses[edges[:, 1]])
    meas += rng.normal(0, 0.01, meas.shape)
    a = rng.normal(0, 1, (len(edges), 3, 3))
    info = a @ np.swapaxes(a, 1, 2) + 3 * np.eye(3)  # symmetric positive definite
    return PoseGraph(ids=ids, poses=poses, edges=ids[edges], measurements=meas,
                     information=info, equivalences=[[ids[1], ids[4]]], name="random")


def test_g2o_round_trip(tmp_path):
    graph = random_graph()
    path = tmp_path / "graph.g2o"
    write_g2o(path, graph)
    back = read_pose_graph(path)
    np.testing.assert_array_equal(back.ids, graph.ids)
    np.testing.assert_array_equal(back.edges, graph.edges)
    np.testing.assert_array_equal(back.equivalences, graph.equivalences)
    np.testing.assert_allclose(back.poses, graph.poses, rtol=1e-10, atol=1e-12)
    np.testing.assert_allclose(back.measurements, graph.measurements, rtol=1e-10, atol=1e-12)
    np.testing.assert_allclose(back.information, graph.information, rtol=1e-10)
    assert back.name == "graph"


def test_written_g2o_matches_gtsam_readg2o(tmp_path):
    gtsam = pytest.importorskip("gtsam")
    graph = random_graph()
    graph.equivalences = np.zeros((0, 2), dtype=np.int64)
    path = tmp_path / "graph.g2o"
    write_g2o(path, graph)
    factors, values = gtsam.readG2o(str(path), False)
    assert_matches_gtsam(read_pose_graph(path), factors, values)


def gtsam_information(factor) -> np.ndarray:
    r = factor.noiseModel().R()
    return r.T @ r


def assert_matches_gtsam(graph: PoseGraph, factors, values):
    """Same vertex poses, edge keys, measurements and information as gtsam's loader."""
    assert values.size() == len(graph.ids)
    poses = [values.atPose2(int(v)) for v in graph.ids]
    np.testing.assert_allclose([[p.x(), p.y(), p.theta()] for p in poses], graph.poses, atol=1e-12)
    between = [factors.at(i) for i in range(factors.size())]
    between = [f for f in between if type(f).__name__ == "BetweenFactorPose2"]
    assert len(between) == len(graph.edges)
    np.testing.assert_array_equal([list(f.keys()) for f in between], graph.edges)
    meas = np.array([[f.measured().x(), f.measured().y(), f.measured().theta()] for f in between])
    np.testing.assert_allclose(meas[:, :2], graph.measurements[:, :2], atol=1e-12)
    np.testing.assert_allclose(se2.wrap_angle(meas[:, 2] - graph.measurements[:, 2]), 0, atol=1e-12)
    info = np.array([gtsam_information(f) for f in between])
    np.testing.assert_allclose(info, graph.information, rtol=1e-7, atol=1e-9)


@pytest.mark.parametrize("name", ["w100.graph", "w10000.graph"])
def test_toro_files_match_gtsam_load2d(name):
    gtsam = pytest.importorskip("gtsam")
    path = gtsam.findExampleDataFile(name)
    graph = read_pose_graph(path)
    factors, values = gtsam.load2D(path)
    assert_matches_gtsam(graph, factors, values)
    lines = [line.split() for line in open(path) if line.startswith("EQUIV")]
    assert len(graph.equivalences) == len(lines) > 0
    np.testing.assert_array_equal(graph.equivalences, [[int(a), int(b)] for _, a, b in lines])


def test_toro_information_order_matches_gtsam(tmp_path):
    """EDGE2 information is ``Ixx Ixy Iyy Itt Ixt Iyt`` (gtsam NoiseFormatTORO)."""
    gtsam = pytest.importorskip("gtsam")
    path = tmp_path / "toro.graph"
    path.write_text(
        "VERTEX2 0 0 0 0\nVERTEX2 1 1 0 0.1\nVERTEX2 2 2 0.5 0.2\n"
        "EDGE2 0 1 1 0.1 0.05 10 1 20 30 2 3\n"
        "EDGE2 1 2 0.9 0.4 0.1 50 -4 40 90 5 -6\n"
    )
    graph = read_pose_graph(path)
    expected = np.array([[10, 1, 2], [1, 20, 3], [2, 3, 30]], dtype=float)
    np.testing.assert_allclose(graph.information[0], expected)
    assert TORO_ORDER == ((0, 0), (0, 1), (1, 1), (2, 2), (0, 2), (1, 2))
    factors, values = gtsam.load2D(str(path), noiseFormat=gtsam.NoiseFormat.NoiseFormatTORO)
    assert_matches_gtsam(graph, factors, values)


def test_noisy_toy_graph_matches_gtsam():
    gtsam = pytest.importorskip("gtsam")
    path = gtsam.findExampleDataFile("noisyToyGraph.txt")
    graph = read_pose_graph(path)
    assert len(graph.ids) == 4 and len(graph.edges) == 5
    factors, values = gtsam.readG2o(path, False)
    assert_matches_gtsam(graph, factors, values)


def test_mixed_formats_fix_and_comments(tmp_path):
    path = tmp_path / "mixed.g2o"
    path.write_text(
        "# mixed\nVERTEX_SE2 0 0 0 0\nVERTEX2 1 1 0 0\nFIX 0\n\n"
        "EDGE_SE2 0 1 1 0 0 1 2 3 4 5 6\nEDGE2 1 0 -1 0 0 1 2 4 6 3 5\nEQUIV 0 1\n"
    )
    graph = read_pose_graph(path)
    sym = np.array([[1, 2, 3], [2, 4, 5], [3, 5, 6]], dtype=float)
    np.testing.assert_allclose(graph.information, [sym, sym])
    np.testing.assert_array_equal(graph.equivalences, [[0, 1]])


@pytest.mark.parametrize(
    "bad, words",
    [
        ("EDGE_SE2 0 1 1 0 0 1 0 0 1 0", ("truncated",)),
        ("EDGE2 0 1 1 0 zero 1 0 1 1 0 0", ("non-numeric", "'zero'")),
        ("EDGE_SE2 0 x 1 0 0 1 0 0 1 0 1", ("integer",)),
        ("VERTEX_SE2 1 0 0", ("truncated",)),
        ("VERTEX_SE2 0 5 5 5", ("duplicate vertex id 0",)),
        ("EDGE_SE2 0 7 1 0 0 1 0 0 1 0 1", ("undeclared vertex id 7",)),
        ("EQUIV 0 9", ("undeclared vertex id 9",)),
        ("VERTEX_XY 5 1 1", ("unknown", "VERTEX_XY")),
    ],
)
def test_malformed_line_names_file_and_line(tmp_path, bad, words):
    path = tmp_path / "bad.g2o"
    path.write_text(f"VERTEX_SE2 0 0 0 0\nVERTEX_SE2 1 1 0 0\n{bad}\n")
    with pytest.raises(LogFormatError) as info:
        read_pose_graph(path)
    assert info.value.line == 3 and str(info.value).startswith(f"{path}:3: ")
    for word in words:
        assert word in str(info.value)


def test_empty_file_names_the_file(tmp_path):
    path = tmp_path / "empty.g2o"
    path.write_text("# nothing\n")
    with pytest.raises(LogFormatError) as info:
        read_pose_graph(path)
    assert info.value.line is None and str(path) in str(info.value)
