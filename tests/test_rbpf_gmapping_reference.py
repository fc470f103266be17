"""The external-gmapping protocol of ``bench rbpf -p gmapping=PATH``, against a fake binary."""

import stat
import sys

import numpy as np
import pytest

from backends.rbpf.gmapping_reference import parse_report, run_gmapping, write_gmapping_log
from toolkit.sim import simulate

#: A stand-in for the C++ binary: it reads the log as the protocol says and answers with
#: the odometry poses shifted by +1 m in x (so that the test sees the file was parsed).
FAKE = """#!{python}
import sys
import numpy as np
log, out, particles, seed = sys.argv[1:5]
with open(log) as f:
    n, b, max_range = f.readline().split()
    angles = np.array(f.readline().split(), float)
    start = np.array(f.readline().split(), float)
    rows = np.array([line.split() for line in f], float)
assert rows.shape == (int(n), 4 + int(b)) and len(angles) == int(b) and len(start) == 3
poses = rows[:, 1:4] + [{shift}, 0.0, 0.0]
np.savetxt(out, poses[:{keep}])
print("some banner")
print("wall_s 1.5")
print("peak_rss_mib 80")
print("particles", particles)
"""


def _fake(tmp_path, shift=1.0, keep="None"):
    path = tmp_path / "fake_gmapping"
    path.write_text(FAKE.format(python=sys.executable, shift=shift, keep=keep))
    path.chmod(path.stat().st_mode | stat.S_IEXEC)
    return str(path)


@pytest.fixture(scope="module")
def log():
    return simulate("office-loop", seed=0).head(30)


def test_the_binary_gets_the_log_and_its_answer_comes_back(tmp_path, log):
    report, trajectory = run_gmapping(_fake(tmp_path), log, particles=7, seed=3)
    assert report["wall_s"] == 1.5 and report["peak_rss_mib"] == 80 and report["particles"] == 7
    expected = log.dead_reckoning().poses + [1.0, 0.0, 0.0]
    np.testing.assert_allclose(trajectory.poses, expected, atol=1e-6)
    np.testing.assert_array_equal(trajectory.stamps, log.stamps)


def test_the_written_log_holds_ranges_angles_and_the_start(tmp_path, log):
    path = tmp_path / "log.txt"
    write_gmapping_log(log, path)
    lines = path.read_text().splitlines()
    assert lines[0].split() == [str(len(log)), str(len(log.scans.angles)),
                                f"{log.scans.max_range:.6f}"]
    np.testing.assert_allclose(np.array(lines[1].split(), float), log.scans.angles, atol=1e-8)
    np.testing.assert_allclose(np.array(lines[2].split(), float), log.initial_pose, atol=1e-8)
    rows = np.array([line.split() for line in lines[3:]], float)
    np.testing.assert_allclose(rows[:, 4:], log.scans.ranges, atol=5e-5)
    np.testing.assert_allclose(rows[:, 0], log.stamps, atol=1e-6)


def test_a_short_trajectory_a_missing_binary_and_a_missing_key_are_errors(tmp_path, log):
    with pytest.raises(RuntimeError, match="wrote 10 poses"):
        run_gmapping(_fake(tmp_path, keep=10), log, particles=1, seed=0)
    with pytest.raises(FileNotFoundError, match="nowhere"):
        run_gmapping(str(tmp_path / "nowhere"), log, particles=1, seed=0)
    with pytest.raises(RuntimeError, match="printed no peak_rss_mib"):
        parse_report("wall_s 2.0\nnoise here\n", "bin")
    assert parse_report("wall_s 2\npeak_rss_mib 3\nname x\n", "bin") == {
        "wall_s": 2.0, "peak_rss_mib": 3.0}


def test_bench_rbpf_runs_the_binary_on_the_same_steps(shared_data, monkeypatch, tmp_path):
    from backends.rbpf.benchmark import bench_rbpf
    monkeypatch.setenv("SLAMKIT_DATA", str(shared_data))
    result = bench_rbpf(log="intel", particles=3, scans=12, optimiser="none",
                        gmapping=_fake(tmp_path))
    assert result["gmapping_wall_s"] == 1.5 and result["gmapping_peak_rss_mb"] == 80
    assert result["gmapping_ms_per_scan"] == pytest.approx(1500.0 / 12)
    assert result["ratio_to_gmapping"] == pytest.approx(result["wall_s"] / 1.5)
