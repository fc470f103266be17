"""Tests of the CARMEN reader: synthetic logs written to tmp_path, and the six shared logs."""

from __future__ import annotations

import gzip
import logging
import time

import numpy as np
import pytest

from evaluation.ate import ate
from toolkit import se2
from toolkit.errors import LogFormatError
from toolkit.io import read_carmen

RNG_SEED = 7


# --- fixture factories -------------------------------------------------------------------


def fmt(values) -> str:
    return " ".join(f"{v:.9g}" for v in values)


def flaser(ranges, pose, odom=None, stamp=1.0) -> str:
    odom = pose if odom is None else odom
    tail = f"{stamp:.6f} host {stamp:.6f}"
    return f"FLASER {len(ranges)} {fmt(ranges)} {fmt(pose)} {fmt(odom)} {tail}"


def odom_line(pose, stamp=1.0) -> str:
    return f"ODOM {fmt(pose)} 0 0 0 {stamp:.6f} host {stamp:.6f}"


def robotlaser(ranges, robot_pose, start=-1.5, res=0.01, max_range=30.0, stamp=1.0) -> str:
    header = f"ROBOTLASER1 0 {start} {res * len(ranges)} {res} {max_range} 0.01 0"
    remissions = "3 0.1 0.2 0.3"
    laser_pose = fmt(robot_pose)  # laser at the robot origin
    tail = f"{fmt(robot_pose)} 0.1 0.0 0.5 0.2 0.0 {stamp:.6f} host {stamp:.6f}"
    return f"{header} {len(ranges)} {fmt(ranges)} {remissions} {laser_pose} {tail}"


def write(tmp_path, lines, name="test.log", gz=False):
    path = tmp_path / name
    text = "\n".join(lines) + "\n"
    if gz:
        path.write_bytes(gzip.compress(text.encode()))
    else:
        path.write_text(text)
    return path


def random_motion(n, rng):
    """Small forward-and-turn increments, shape (n, 3)."""
    return np.column_stack(
        [rng.uniform(0.1, 0.5, n), rng.normal(0, 0.02, n), rng.normal(0, 0.2, n)]
    )


def corrected_log(n_scans=12, beams=180, rng=None):
    """A synthetic 'corrected' log and the truth it encodes.

    Returns lines, corrected poses P (N, 3), raw increments u (N - 1, 3).
    """
    rng = np.random.default_rng(RNG_SEED) if rng is None else rng
    truth = se2.chain(np.array([1.0, -2.0, 0.3]), random_motion(n_scans - 1, rng))
    raw = random_motion(n_scans - 1, rng)  # what the wheels measured
    lines = ["# synthetic corrected log", "PARAM robot_front_laser_max 10 host 0"]
    lines += [odom_line(np.zeros(3)) for _ in range(3)]
    for k in range(n_scans):
        if k > 0:  # raw wheel odometry on top of the previous anchor, in two ODOM messages
            half = se2.compose(truth[k - 1], raw[k - 1] * 0.5)
            lines += [odom_line(half), odom_line(se2.compose(truth[k - 1], raw[k - 1]))]
        ranges = rng.uniform(0.5, 20.0, beams)
        ranges[::7] = 81.91
        lines.append(flaser(ranges, truth[k], stamp=float(k)))
        lines += [odom_line(truth[k], stamp=0.0), f"NEFF {rng.uniform(5, 30):.4f}"]
    return lines, truth, raw


def raw_log(n_scans=10, beams=181, rng=None):
    """A synthetic raw log: odometry poses in FLASER, free-running ODOM in between."""
    rng = np.random.default_rng(RNG_SEED) if rng is None else rng
    odom = se2.chain(np.array([0.5, 0.5, -1.0]), random_motion(n_scans - 1, rng))
    lines = []
    for k in range(n_scans):
        lines.append(odom_line(se2.compose(odom[k], [0.05, 0, 0.01])))
        ranges = rng.uniform(0.5, 7.0, beams)
        ranges[3:6] = 8.0
        lines.append(flaser(ranges, odom[k], stamp=0.1 * k))
    return lines, odom


# --- synthetic logs ----------------------------------------------------------------------


def test_corrected_log_recovers_raw_increments_and_reference(tmp_path):
    lines, truth, raw = corrected_log()
    log = read_carmen(write(tmp_path, lines))
    assert log.metadata.extra["odometry_convention"] == "corrected"
    assert len(log) == len(truth)
    np.testing.assert_allclose(log.reference.poses, truth, atol=1e-7)
    np.testing.assert_allclose(log.odometry, raw, atol=1e-6)
    np.testing.assert_allclose(log.initial_pose, truth[0], atol=1e-8)
    np.testing.assert_allclose(log.stamps, np.arange(len(truth)))
    # Chaining the raw increments from P_0 is the dead reckoning, not the reference.
    np.testing.assert_allclose(log.dead_reckoning().poses, se2.chain(truth[0], raw), atol=1e-5)


def test_raw_log_uses_scan_odometry_fields(tmp_path):
    lines, odom = raw_log()
    log = read_carmen(write(tmp_path, lines))
    assert log.metadata.extra["odometry_convention"] == "raw"
    assert log.reference is None
    np.testing.assert_allclose(log.initial_pose, odom[0], atol=1e-8)
    np.testing.assert_allclose(log.odometry, se2.between(odom[:-1], odom[1:]), atol=1e-7)
    np.testing.assert_allclose(log.dead_reckoning().poses, odom, atol=1e-6)


def test_partially_anchored_log_is_raw_with_a_warning(tmp_path, caplog):
    lines, _, _ = corrected_log(n_scans=8)
    anchors = [i for i, line in enumerate(lines)
               if line.startswith("ODOM") and " 0.000000 host" in line]
    del lines[anchors[2]]  # one scan loses its re-anchoring ODOM
    with caplog.at_level(logging.WARNING, logger="toolkit.io.carmen"):
        log = read_carmen(write(tmp_path, lines))
    assert log.metadata.extra["odometry_convention"] == "raw"
    assert any("re-anchor" in r.getMessage() for r in caplog.records)


def test_gzip_detected_by_magic_bytes_not_suffix(tmp_path):
    lines, _, _ = corrected_log()
    plain = read_carmen(write(tmp_path, lines, name="a.log"))
    gz_as_log = read_carmen(write(tmp_path, lines, name="b.log", gz=True))
    plain_as_gz = read_carmen(write(tmp_path, lines, name="c.log.gz"))
    for other in (gz_as_log, plain_as_gz):
        np.testing.assert_array_equal(other.scans.ranges, plain.scans.ranges)
        np.testing.assert_array_equal(other.odometry, plain.odometry)
        assert other.reference == plain.reference
    assert plain_as_gz.metadata.name == "c"
    assert plain.metadata.source == "carmen" and plain.metadata.path.endswith("a.log")


def test_metadata_name_strips_suffixes(tmp_path):
    lines, _, _ = corrected_log()
    assert read_carmen(write(tmp_path, lines, "intel-corrected.log.gz", gz=True)).metadata.name == (
        "intel-corrected"
    )
    assert read_carmen(write(tmp_path, lines, "run.clf")).metadata.name == "run"


@pytest.mark.parametrize("beams, step", [(180, np.pi / 180), (360, np.pi / 360),
                                          (181, np.pi / 180), (361, np.pi / 360)])
def test_flaser_beam_angles(tmp_path, beams, step):
    lines, _, _ = corrected_log(n_scans=3, beams=beams)
    scans = read_carmen(write(tmp_path, lines)).scans
    assert scans.angles[0] == pytest.approx(-np.pi / 2)
    np.testing.assert_allclose(np.diff(scans.angles), step)
    if beams % 2:
        assert scans.angles[-1] == pytest.approx(np.pi / 2)


def test_max_range_from_repeated_largest_reading(tmp_path):
    lines, _, _ = corrected_log()
    log = read_carmen(write(tmp_path, lines))
    assert log.scans.max_range == pytest.approx(81.91)
    assert log.metadata.extra["max_range"] == pytest.approx(81.91)
    assert not log.scans.valid[:, ::7].any() and log.scans.valid[:, 1].all()


def test_no_return_band_below_the_largest_reading(tmp_path):
    """Like edmonton: no-returns spread over 51.09..51.16 m; 51.15 must not be a hit."""
    band = [51.16, 51.15, 51.15, 51.09, 51.09, 51.14, 49.9]
    lines = [flaser(band + [3.0] * 173, np.zeros(3), stamp=k) for k in range(4)]
    scans = read_carmen(write(tmp_path, lines)).scans
    assert scans.max_range == pytest.approx(51.09)
    assert scans.valid[0].tolist()[:7] == [False] * 6 + [True]


def test_without_repeated_maximum_every_reading_is_a_hit(tmp_path):
    lines = [flaser([1.0 + k, 2.0, 3.0 + 0.1 * k], np.zeros(3), stamp=k) for k in range(3)]
    scans = read_carmen(write(tmp_path, lines)).scans
    assert scans.valid.all()
    assert scans.max_range > 3.2


def test_invalid_ranges_become_no_returns_with_one_warning(tmp_path, caplog):
    lines, _, _ = corrected_log(n_scans=5)
    scan_lines = [i for i, line in enumerate(lines) if line.startswith("FLASER")]
    for idx, beam, bad in ((scan_lines[1], 1, "nan"), (scan_lines[1], 2, "-1.5"),
                           (scan_lines[3], 1, "inf")):
        tokens = lines[idx].split()
        tokens[2 + beam] = bad
        lines[idx] = " ".join(tokens)
    path = write(tmp_path, lines)
    with caplog.at_level(logging.WARNING, logger="toolkit.io.carmen"):
        log = read_carmen(path)
    warnings = [r for r in caplog.records if r.levelno == logging.WARNING]
    assert len(warnings) == 1
    message = warnings[0].getMessage()
    assert str(path) in message and f"line {scan_lines[1] + 1}" in message and " 3 " in message
    assert log.metadata.extra["invalid_ranges"] == 3
    assert np.all(np.isfinite(log.scans.ranges)) and np.all(log.scans.ranges >= 0)
    assert (~log.scans.valid[1]).sum() > (~log.scans.valid[0]).sum()


def test_robotlaser1(tmp_path):
    rng = np.random.default_rng(RNG_SEED)
    poses = se2.chain(np.array([2.0, 1.0, 0.5]), random_motion(5, rng))
    lines = ["PARAM x 1 host 0"]
    for k, pose in enumerate(poses):
        ranges = rng.uniform(0.2, 25.0, 50)
        ranges[[4, 9]] = 30.0
        lines += [robotlaser(ranges, pose, stamp=float(k)), odom_line(pose)]
    log = read_carmen(write(tmp_path, lines))
    assert log.metadata.extra["laser_message"] == "ROBOTLASER1"
    np.testing.assert_allclose(log.scans.angles, -1.5 + 0.01 * np.arange(50))
    assert log.scans.max_range == pytest.approx(30.0)
    assert (~log.scans.valid).sum() == 2 * len(poses)
    np.testing.assert_allclose(log.stamps, np.arange(len(poses)))
    # Every scan is followed by an ODOM at its pose: the corrected convention applies.
    assert log.metadata.extra["odometry_convention"] == "corrected"
    np.testing.assert_allclose(log.reference.poses, poses, atol=1e-7)


def test_robotlaser1_raw_and_header_max_range(tmp_path):
    rng = np.random.default_rng(RNG_SEED)
    poses = se2.chain(np.zeros(3), random_motion(3, rng))
    lines = [robotlaser(rng.uniform(0.2, 25.0, 20), p, max_range=40.0) for p in poses]
    log = read_carmen(write(tmp_path, lines))
    assert log.metadata.extra["odometry_convention"] == "raw"
    assert log.scans.max_range == pytest.approx(40.0)
    np.testing.assert_allclose(log.dead_reckoning().poses, poses, atol=1e-6)


# --- malformed input ---------------------------------------------------------------------


def assert_error_at(path, line, *words):
    with pytest.raises(LogFormatError) as info:
        read_carmen(path)
    err = info.value
    assert err.path == str(path) and err.line == line
    assert str(err).startswith(f"{path}:{line}: ")
    for word in words:
        assert word in str(err)


def test_truncated_flaser_line(tmp_path):
    lines, _, _ = corrected_log(n_scans=4)
    idx = [i for i, line in enumerate(lines) if line.startswith("FLASER")][2]
    lines[idx] = lines[idx][: len(lines[idx]) // 2].rsplit(" ", 1)[0]
    assert_error_at(write(tmp_path, lines, gz=True), idx + 1, "FLASER", "truncated")


def test_non_numeric_range(tmp_path):
    lines, _, _ = corrected_log(n_scans=4)
    idx = [i for i, line in enumerate(lines) if line.startswith("FLASER")][1]
    tokens = lines[idx].split()
    tokens[10] = "1.2.3"
    lines[idx] = " ".join(tokens)
    assert_error_at(write(tmp_path, lines), idx + 1, "non-numeric", "'1.2.3'")


@pytest.mark.parametrize(
    "bad_line, words",
    [
        ("FLASER abc 1 2", ("integer", "'abc'")),
        ("FLASER", ("truncated",)),
        ("ODOM 1 2 3 0 0 0 0.5 host", ("ODOM", "truncated")),
        ("ODOM 1 2 x 0 0 0 0.5 host 0.5", ("non-numeric", "'x'")),
        ("FLASER 3 1 2 3 0 0 0 0 0 0 0.5 host 0.5 extra", ("too long",)),
        ("FLASER 3 1 2 3 0 0 nan 0 0 0 0.5 host 0.5", ("non-finite",)),
    ],
)
def test_malformed_lines_name_file_and_line(tmp_path, bad_line, words):
    good = [flaser([1.0, 2.0, 3.0], np.zeros(3)), odom_line(np.zeros(3))]
    path = write(tmp_path, good + ["NEFF 3", bad_line] + good)
    assert_error_at(path, 4, *words)


def test_beam_count_change_is_an_error(tmp_path):
    lines = [flaser([1.0, 2.0, 3.0], np.zeros(3)), flaser([1.0, 2.0], np.zeros(3))]
    assert_error_at(write(tmp_path, lines), 2, "beams")


@pytest.mark.parametrize(
    "content", ["", "\n\n", "# only a comment\nPARAM a 1 host 0\nODOM 0 0 0 0 0 0 1 h 1\n"]
)
def test_empty_file_names_the_file(tmp_path, content):
    path = tmp_path / "empty.log"
    path.write_text(content)
    with pytest.raises(LogFormatError) as info:
        read_carmen(path)
    assert info.value.path == str(path) and info.value.line is None
    assert str(path) in str(info.value)


def test_corrupt_gzip_is_a_format_error(tmp_path):
    lines, _, _ = corrected_log(n_scans=4)
    data = gzip.compress(("\n".join(lines)).encode())
    path = tmp_path / "cut.log.gz"
    path.write_bytes(data[: len(data) // 2])
    with pytest.raises(LogFormatError, match="gzip"):
        read_carmen(path)


# --- the shared logs ---------------------------------------------------------------------

#: name: (scans, beams, dead-reckoning ATE RMSE in metres) from shared/data/README.md
SHARED_LOGS = {
    "intel": (910, 180, 24.02),
    "aces": (440, 180, 5.42),
    "freiburg-079": (4791, 360, 14.12),
    "fhw": (488, 180, 26.16),
    "freiburg-101": (292, 360, 8.56),
    "edmonton": (340, 180, 2.48),
}


@pytest.mark.parametrize("name", list(SHARED_LOGS))
def test_shared_log_reproduces_dead_reckoning_check_figure(shared_data, name):
    scans, beams, figure = SHARED_LOGS[name]
    start = time.perf_counter()
    log = read_carmen(shared_data / "carmen" / f"{name}-corrected.log.gz")
    elapsed = time.perf_counter() - start
    assert elapsed < 5.0, f"reading {name} took {elapsed:.2f} s"
    assert log.metadata.extra["odometry_convention"] == "corrected"
    assert len(log) == scans and log.scans.ranges.shape == (scans, beams)
    assert log.metadata.name == f"{name}-corrected"
    assert 50.0 <= log.scans.max_range <= 82.0
    result = ate(log.reference, log.dead_reckoning())
    assert result.rmse == pytest.approx(figure, abs=0.01)
    # The reference itself must not leak into the odometry (that would score ~0.07 m).
    assert result.rmse > 1.0
