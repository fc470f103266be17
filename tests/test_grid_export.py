"""Map export: PGM + YAML for ROS map_server (read back), and PNG (decoded back)."""

import struct
import zlib

import numpy as np
import pytest
import yaml

from toolkit.grid import (
    CountGrid, GridSpec, LogOddsGrid, map_image, occupancy_probability, read_pgm, write_map,
    write_png,
)


def _grid():
    occupied = np.array([[3, 0, 1], [0, 0, 0]], np.int32)  # row 0 is the lowest y
    empty = np.array([[0, 4, 1], [0, 2, 0]], np.int32)
    return CountGrid(GridSpec(0.05, (-1.5, 2.25), (2, 3)), occupied, empty)


def test_occupancy_probability_nan_for_unknown():
    prob = occupancy_probability(_grid())
    assert prob[0].tolist() == [1.0, 0.0, 0.5]
    assert prob[1, 1] == 0.0 and np.isnan(prob[1, 0]) and np.isnan(prob[1, 2])
    lo = LogOddsGrid(GridSpec(1.0, (0.0, 0.0), (1, 2)), np.array([[0.0, np.log(3.0)]]))
    assert np.isnan(occupancy_probability(lo)[0, 0])
    assert occupancy_probability(lo)[0, 1] == pytest.approx(0.75)


def test_pgm_and_yaml_round_trip(tmp_path):
    pgm, yaml_path = write_map(_grid(), tmp_path / "map")
    assert (pgm.name, yaml_path.name) == ("map.pgm", "map.yaml")
    assert pgm.read_bytes().startswith(b"P5\n3 2\n255\n")
    pixels = read_pgm(pgm)
    # image row 0 is the top (largest y): grid row 1 first
    assert pixels.tolist() == [[205, 255, 205], [0, 255, 128]]
    meta = yaml.safe_load(yaml_path.read_text())
    assert meta == {"image": "map.pgm", "resolution": 0.05, "origin": [-1.5, 2.25, 0.0],
                    "negate": 0, "occupied_thresh": 0.65, "free_thresh": 0.196}


def test_log_odds_grid_exports_too(tmp_path):
    lo = LogOddsGrid(GridSpec(1.0, (0.0, 0.0), (1, 3)), np.array([[-5.0, 0.0, 5.0]]))
    pgm, _ = write_map(lo, tmp_path / "lo")
    assert read_pgm(pgm).tolist() == [[253, 205, 2]]  # p = 0.0067, 0.9933


def test_png_is_a_valid_greyscale_image(tmp_path):
    path = write_png(_grid(), tmp_path / "map.png")
    data = path.read_bytes()
    assert data[:8] == b"\x89PNG\r\n\x1a\n"
    chunks, pos = {}, 8
    while pos < len(data):
        (length,) = struct.unpack(">I", data[pos:pos + 4])
        kind, body = data[pos + 4:pos + 8], data[pos + 8:pos + 8 + length]
        (crc,) = struct.unpack(">I", data[pos + 8 + length:pos + 12 + length])
        assert crc == zlib.crc32(kind + body) & 0xFFFFFFFF
        chunks[kind] = body
        pos += 12 + length
    width, height, depth, colour = struct.unpack(">IIBB", chunks[b"IHDR"][:10])
    assert (width, height, depth, colour) == (3, 2, 8, 0)
    raw = np.frombuffer(zlib.decompress(chunks[b"IDAT"]), np.uint8).reshape(2, 4)
    assert np.array_equal(raw[:, 1:], map_image(_grid())) and not raw[:, 0].any()
