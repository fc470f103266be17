"""Tests of the TUM trajectory reader and writer, including evo's reader on written files."""

from __future__ import annotations

import gzip

import numpy as np
import pytest

from toolkit.errors import LogFormatError
from toolkit.io import read_tum, write_tum
from toolkit.types import Trajectory


def make_trajectory(n=50, seed=3) -> Trajectory:
    rng = np.random.default_rng(seed)
    stamps = 1.6e9 + np.cumsum(rng.uniform(0.05, 0.2, n))
    theta = rng.uniform(-np.pi, np.pi, n)
    theta[:3] = [np.pi - 1e-9, -np.pi, 0.0]  # headings at the wrap-around
    poses = np.column_stack([rng.normal(0, 30, n), rng.normal(0, 30, n), theta])
    return Trajectory(stamps, poses)


def test_round_trip(tmp_path):
    trajectory = make_trajectory()
    path = tmp_path / "traj.txt"
    write_tum(path, trajectory)
    back = read_tum(path)
    assert back == trajectory
    np.testing.assert_allclose(back.stamps, trajectory.stamps, rtol=0, atol=1e-9)
    np.testing.assert_allclose(back.xy, trajectory.xy, rtol=1e-11, atol=1e-9)


def test_written_file_is_read_by_evo(tmp_path):
    file_interface = pytest.importorskip("evo.tools.file_interface")
    trajectory = make_trajectory()
    path = tmp_path / "traj.tum"
    write_tum(path, trajectory)
    evo_traj = file_interface.read_tum_trajectory_file(str(path))
    np.testing.assert_allclose(evo_traj.timestamps, trajectory.stamps, atol=1e-9)
    np.testing.assert_allclose(evo_traj.positions_xyz[:, :2], trajectory.xy, atol=1e-9)
    np.testing.assert_allclose(evo_traj.positions_xyz[:, 2], 0.0)
    w, x, y, z = evo_traj.orientations_quat_wxyz.T
    np.testing.assert_allclose(x, 0.0, atol=1e-12)
    np.testing.assert_allclose(y, 0.0, atol=1e-12)
    yaw = 2.0 * np.arctan2(z, w)
    np.testing.assert_allclose(np.cos(yaw - trajectory.poses[:, 2]), 1.0, atol=1e-12)


def test_reads_evo_written_3d_file_projected_to_yaw(tmp_path):
    file_interface = pytest.importorskip("evo.tools.file_interface")
    trajectory_mod = pytest.importorskip("evo.core.trajectory")
    yaw, roll = np.array([0.3, -2.5, 3.0]), np.array([0.2, -0.1, 0.05])
    # q = q_z(yaw) * q_x(roll): a small roll under the heading; its z-y-x yaw is `yaw`.
    cz, sz, cx, sx = np.cos(yaw / 2), np.sin(yaw / 2), np.cos(roll / 2), np.sin(roll / 2)
    quat_wxyz = np.column_stack([cz * cx, cz * sx, sz * sx, sz * cx])
    xyz = np.array([[1.0, 2.0, 0.5], [3.0, -1.0, 0.4], [0.0, 0.0, 0.0]])
    evo_traj = trajectory_mod.PoseTrajectory3D(xyz, quat_wxyz, np.array([0.0, 1.0, 2.0]))
    path = tmp_path / "evo.tum"
    file_interface.write_tum_trajectory_file(str(path), evo_traj)
    back = read_tum(path)
    np.testing.assert_allclose(back.xy, xyz[:, :2])
    np.testing.assert_allclose(back.poses[:, 2], yaw, atol=1e-9)


def test_unnormalised_quaternion_comments_blank_lines_and_gzip(tmp_path):
    half = 0.4
    text = (
        "# stamp x y z qx qy qz qw\n\n"
        f"0.5 1 2 0 0 0 {3 * np.sin(half)} {3 * np.cos(half)}\n"
        "1.5 2 3 0 0 0 0 -1\n"
    )
    path = tmp_path / "t.txt"
    path.write_bytes(gzip.compress(text.encode()))
    back = read_tum(path)
    np.testing.assert_allclose(back.poses, [[1, 2, 2 * half], [2, 3, 0.0]], atol=1e-12)
    np.testing.assert_allclose(back.stamps, [0.5, 1.5])


@pytest.mark.parametrize(
    "bad, words",
    [
        ("2.0 1 2 0 0 0 0", ("truncated", "8")),
        ("2.0 1 2 0 0 0 0 1 9", ("too long",)),
        ("2.0 1 two 0 0 0 0 1", ("non-numeric", "'two'")),
        ("2.0 1 nan 0 0 0 0 1", ("non-finite",)),
        ("2.0 1 2 0 0 0 0 0", ("zero quaternion",)),
    ],
)
def test_malformed_line_names_file_and_line(tmp_path, bad, words):
    path = tmp_path / "bad.txt"
    path.write_text(f"# header\n1.0 0 0 0 0 0 0 1\n{bad}\n3.0 0 0 0 0 0 0 1\n")
    with pytest.raises(LogFormatError) as info:
        read_tum(path)
    assert info.value.line == 3 and str(info.value).startswith(f"{path}:3: ")
    for word in words:
        assert word in str(info.value)


def test_empty_file_names_the_file(tmp_path):
    path = tmp_path / "empty.txt"
    path.write_text("# nothing here\n\n")
    with pytest.raises(LogFormatError) as info:
        read_tum(path)
    assert info.value.line is None and str(path) in str(info.value)
