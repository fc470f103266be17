"""The kiss-icp backend: accuracy on a simulated loop, repeatability, faithfulness to kiss-icp's
own loop, config rules, the SE(2) <-> SE(3) lifting, and the missing-package error."""

import json
import subprocess
import sys

import numpy as np
import pytest
from pydantic import ValidationError

import backends.kiss_icp_odometry  # noqa: F401  (registers "kiss-icp")
from backends.kiss_icp_odometry import (
    KissICPBackend, KissICPConfig, lift_scans, matrix_to_pose, pose_to_matrix)
from backends.kiss_icp_odometry.backend import kiss_config, make_kiss_icp, register_frame
from backends.kiss_icp_odometry.benchmark import direct_poses, paired_overhead
from evaluation.ate import ate
from helpers import ROOT
from toolkit import se2
from toolkit.errors import MissingDependencyError, NotApplicableError
from toolkit.registry import get_backend, make_backend
from toolkit.sim import SimulationConfig, simulate
from toolkit.types import Log


@pytest.fixture(scope="module")
def loop() -> Log:
    return simulate("office-loop", seed=0, config=SimulationConfig())


def run(log: Log, **params):
    return KissICPBackend(KissICPConfig(**params)).run(log, np.random.default_rng(0))


def test_registered_with_its_needs():
    cls = get_backend("kiss-icp")
    assert cls is KissICPBackend and cls.Config is KissICPConfig
    assert cls.needs == {"odometry", "scans"}
    assert make_backend("kiss-icp", {"voxel_size": 0.5}).config.voxel_size == 0.5


def test_beats_dead_reckoning_and_keeps_the_log_frame(loop):
    estimate = run(loop)
    dead_reckoning = ate(loop.reference, loop.dead_reckoning()).rmse
    # Dead reckoning ~1.05 m, kiss-icp with the odometry guess ~0.24 m. kiss-icp's own
    # 100 m / 1 m settings (~1.8 m) and the constant-velocity guess (~7 m) fail this.
    assert dead_reckoning > 0.8
    assert ate(loop.reference, estimate.trajectory).rmse < 0.5 * dead_reckoning
    np.testing.assert_array_equal(estimate.trajectory.stamps, loop.stamps)
    np.testing.assert_allclose(estimate.trajectory.poses[0], loop.initial_pose, atol=1e-12)
    # Not only the first pose: unaligned, the estimate stays near the reference.
    err = np.hypot(*(estimate.trajectory.xy - loop.reference.xy).T)
    assert np.median(err) < 0.5


def test_diagnostics_per_step_and_serialisable(loop):
    d = run(loop).diagnostics
    for key in ("points", "frame_points", "threshold", "correction_m", "correction_rad"):
        assert len(d[key]) == len(loop), key
    assert d["threshold"][0] == KissICPConfig().initial_threshold
    assert 0 < np.median(d["points"]) <= np.median(d["frame_points"])
    assert d["seconds"] > 0 and d["voxel_size"] == 0.3 and d["initial_guess"] == "odometry"
    json.dumps(d)


def test_same_config_same_result(loop):
    a, b = run(loop), run(loop)
    np.testing.assert_array_equal(a.trajectory.poses, b.trajectory.poses)
    assert a.diagnostics["threshold"] == b.diagnostics["threshold"]
    c = run(loop, initial_guess="constant_velocity")
    assert not np.allclose(a.trajectory.poses, c.trajectory.poses)


def test_register_frame_is_kiss_icps_own_bit_for_bit(loop):
    """With kiss-icp's prediction, the re-typed register_frame is KissICP.register_frame."""
    config = KissICPConfig()
    ours, theirs = make_kiss_icp(config), make_kiss_icp(config)
    for frame in lift_scans(loop.scans)[:150]:
        register_frame(ours, frame, ours.last_pose @ ours.last_delta)
        theirs.register_frame(frame, np.zeros(0))
        np.testing.assert_array_equal(ours.last_pose, theirs.last_pose)
        np.testing.assert_array_equal(ours.last_delta, theirs.last_delta)
    np.testing.assert_array_equal(ours.local_map.point_cloud(), theirs.local_map.point_cloud())
    assert ours.adaptive_threshold.get_threshold() == theirs.adaptive_threshold.get_threshold()


@pytest.mark.parametrize("mode", ["constant_velocity", "odometry"])
def test_backend_poses_are_kiss_icps_loop_from_the_initial_pose(loop, mode):
    """The backend = KissICP.register_frame on every scan (with last_delta set to the odometry
    increment in odometry mode), left-composed with the initial pose."""
    config = KissICPConfig(initial_guess=mode)
    estimate = KissICPBackend(config).run(loop, np.random.default_rng(0))
    odometry = pose_to_matrix(loop.odometry) if mode == "odometry" else None
    theirs = se2.compose(loop.initial_pose,
                         matrix_to_pose(direct_poses(lift_scans(loop.scans), odometry, config)))
    np.testing.assert_allclose(estimate.trajectory.poses[:, :2], theirs[:, :2], atol=1e-9)
    np.testing.assert_allclose(se2.wrap_angle(estimate.trajectory.poses[:, 2] - theirs[:, 2]),
                               0.0, atol=1e-12)


def test_benchmark_overhead_is_taken_within_each_pair():
    # The machine slows down threefold after the first pair; each pair is 5 % apart.
    backend, direct = [1.05, 3.15, 3.15], [1.0, 3.0, 3.0]
    assert paired_overhead(backend, direct) == pytest.approx(0.05)
    # It slows down within the second pair: one pair is outvoted. The ratio of the median
    # times would say -65 %.
    backend, direct = [1.05, 1.05, 3.15], [1.0, 3.0, 3.0]
    assert paired_overhead(backend, direct) == pytest.approx(0.05)
    with pytest.raises(ValueError):
        paired_overhead([1.0, 2.0], [1.0])


def test_config_rejects_unknown_and_inconsistent_fields():
    with pytest.raises(ValidationError):
        KissICPConfig(voxelsize=0.5)
    with pytest.raises(ValidationError):
        KissICPConfig(initial_guess="imu")
    with pytest.raises(ValidationError, match="min_range"):
        KissICPConfig(min_range=30.0, max_range=20.0)


def test_voxel_size_follows_kiss_icps_rule_when_none():
    assert KissICPConfig(max_range=50.0, voxel_size=None).resolved_voxel_size == 0.5
    assert KissICPConfig(max_range=50.0, voxel_size=0.2).resolved_voxel_size == 0.2
    shipped = KissICPConfig.kiss_icp_defaults()
    assert (shipped.max_range, shipped.resolved_voxel_size) == (100.0, 1.0)


def test_kiss_icp_defaults_are_kiss_icps_own_settings():
    from kiss_icp.config import load_config

    theirs = load_config(None).model_dump()
    theirs["data"]["deskew"] = False
    ours = kiss_config(KissICPConfig.kiss_icp_defaults(max_num_threads=0)).model_dump()
    assert ours == theirs


def test_lift_and_project_round_trip_exactly():
    rng = np.random.default_rng(1)
    poses = np.column_stack([rng.uniform(-50, 50, (100, 2)), rng.uniform(-np.pi, np.pi, 100)])
    m = pose_to_matrix(poses)
    np.testing.assert_allclose(np.swapaxes(m[:, :3, :3], 1, 2) @ m[:, :3, :3],
                               np.broadcast_to(np.eye(3), (100, 3, 3)), atol=1e-15)
    back = matrix_to_pose(m)
    np.testing.assert_array_equal(back[:, :2], poses[:, :2])
    np.testing.assert_allclose(se2.wrap_angle(back[:, 2] - poses[:, 2]), 0.0, atol=1e-15)
    np.testing.assert_array_equal(pose_to_matrix(back), m)
    # Matrix products are SE(2) composition.
    a, b = poses[:50], poses[50:]
    composed = matrix_to_pose(pose_to_matrix(a) @ pose_to_matrix(b))
    np.testing.assert_allclose(composed[:, :2], se2.compose(a, b)[:, :2], atol=1e-12)
    np.testing.assert_allclose(se2.wrap_angle(composed[:, 2] - se2.compose(a, b)[:, 2]), 0.0,
                               atol=1e-12)


def test_scans_lift_to_their_hits_at_z_zero(loop):
    frames = lift_scans(loop.scans)
    assert len(frames) == len(loop)
    for k in (0, 100, len(loop) - 1):
        assert frames[k].flags.c_contiguous
        np.testing.assert_array_equal(frames[k][:, 2], 0.0)
        np.testing.assert_allclose(frames[k][:, :2], loop.scans.points(k), atol=1e-12)
    assert sum(len(f) for f in frames) == loop.scans.valid.sum() < loop.scans.ranges.size


def test_needs_scans(loop):
    no_scans = Log(loop.stamps, loop.odometry, loop.metadata, initial_pose=loop.initial_pose)
    with pytest.raises(NotApplicableError, match="scans"):
        KissICPBackend().run(no_scans, np.random.default_rng(0))


def test_missing_kiss_icp_names_the_package(loop, monkeypatch):
    for name in [m for m in sys.modules if m == "kiss_icp" or m.startswith("kiss_icp.")]:
        monkeypatch.delitem(sys.modules, name)
    monkeypatch.setitem(sys.modules, "kiss_icp", None)  # import kiss_icp -> ImportError
    with pytest.raises(MissingDependencyError, match="pip install kiss-icp"):
        KissICPBackend().run(loop, np.random.default_rng(0))


def test_importing_the_backend_does_not_import_kiss_icp():
    code = "import sys, backends.kiss_icp_odometry; print('kiss_icp' in sys.modules)"
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                         check=True, cwd=ROOT)
    assert out.stdout.strip() == "False"
