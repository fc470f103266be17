"""Maps out of slamkit: PGM + YAML for ROS ``map_server``, and PNG.

Pixels follow ``map_server`` with ``negate: 0``: a cell of occupancy probability ``p`` is
grey level ``round(255 (1 - p))`` (0 black = occupied, 254/255 white = free), an unknown cell
is 205. Image row 0 is the top of the map (the largest y); the YAML ``origin`` is the
lower-left corner of the bottom-left pixel. Written with the standard library only (PNG by
zlib), so the core needs no imaging package.
"""

from __future__ import annotations

import struct
import zlib
from pathlib import Path

import numpy as np

from toolkit.grid.counts import CountGrid
from toolkit.grid.logodds import LogOddsGrid

#: Grey level of unknown cells (ROS map_server convention).
UNKNOWN_GREY = 205
OCCUPIED_THRESH = 0.65
FREE_THRESH = 0.196

Grid = CountGrid | LogOddsGrid


def occupancy_probability(grid: Grid) -> np.ndarray:
    """Occupancy probability of every cell, float64 of the grid's shape; NaN where unknown.

    A :class:`CountGrid` gives ``occ / (occ + emp)`` (unknown: no beam touched the cell); a
    :class:`LogOddsGrid` gives ``1 - 1 / (1 + exp(l))`` (unknown: exactly the prior 0).
    """
    if isinstance(grid, CountGrid):
        occ = grid.occupied.astype(np.float64)
        total = occ + grid.empty
        with np.errstate(invalid="ignore", divide="ignore"):
            return np.where(total > 0, occ / total, np.nan)
    if isinstance(grid, LogOddsGrid):
        lo = grid.log_odds.astype(np.float64)
        return np.where(lo != 0.0, 1.0 - 1.0 / (1.0 + np.exp(lo)), np.nan)
    raise TypeError(f"not a grid: {type(grid).__name__}")


def map_image(grid: Grid) -> np.ndarray:
    """The map as an 8-bit grey image (H, W), row 0 at the top (largest y)."""
    if grid.spec.shape[0] == 0 or grid.spec.shape[1] == 0:
        raise ValueError("cannot make an image of an empty grid")
    prob = occupancy_probability(grid)
    grey = np.full(prob.shape, UNKNOWN_GREY, dtype=np.uint8)
    known = ~np.isnan(prob)
    grey[known] = np.rint(255.0 * (1.0 - prob[known])).astype(np.uint8)
    return np.ascontiguousarray(grey[::-1])


def write_map(grid: Grid, stem: str | Path) -> tuple[Path, Path]:
    """Write ``<stem>.pgm`` (binary P5) and ``<stem>.yaml`` for ROS ``map_server``.

    Parameters
    ----------
    grid : CountGrid or LogOddsGrid
    stem : path-like
        Output path without suffix; its folder must exist.

    Returns
    -------
    (pgm_path, yaml_path) : tuple of Path
    """
    pgm, yaml_path = Path(f"{stem}.pgm"), Path(f"{stem}.yaml")
    image = map_image(grid)
    height, width = image.shape
    pgm.write_bytes(b"P5\n%d %d\n255\n" % (width, height) + image.tobytes())
    x0, y0 = grid.spec.origin
    yaml_path.write_text(
        f"image: {pgm.name}\n"
        f"resolution: {grid.spec.resolution:.10g}\n"
        f"origin: [{x0:.10g}, {y0:.10g}, 0.0]\n"
        "negate: 0\n"
        f"occupied_thresh: {OCCUPIED_THRESH}\n"
        f"free_thresh: {FREE_THRESH}\n")
    return pgm, yaml_path


def read_pgm(path: str | Path) -> np.ndarray:
    """Read a binary (P5, 8-bit) PGM as uint8 (H, W), row 0 at the top."""
    data = Path(path).read_bytes()
    fields, pos = [], 0
    while len(fields) < 4:
        while data[pos:pos + 1].isspace():
            pos += 1
        if data[pos:pos + 1] == b"#":
            pos = data.index(b"\n", pos) + 1
            continue
        end = pos
        while not data[end:end + 1].isspace():
            end += 1
        fields.append(data[pos:end])
        pos = end
    if fields[0] != b"P5" or int(fields[3]) != 255:
        raise ValueError(f"{path}: not an 8-bit binary PGM")
    width, height = int(fields[1]), int(fields[2])
    pixels = np.frombuffer(data, dtype=np.uint8, count=width * height, offset=pos + 1)
    return pixels.reshape(height, width).copy()


def write_png(grid: Grid, path: str | Path) -> Path:
    """Write the map image (:func:`map_image`) as an 8-bit greyscale PNG."""
    path = Path(path)
    image = map_image(grid)
    height, width = image.shape
    raw = np.hstack([np.zeros((height, 1), np.uint8), image]).tobytes()  # filter 0 per row

    def chunk(kind: bytes, body: bytes) -> bytes:
        return (struct.pack(">I", len(body)) + kind + body
                + struct.pack(">I", zlib.crc32(kind + body) & 0xFFFFFFFF))

    header = struct.pack(">IIBBBBB", width, height, 8, 0, 0, 0, 0)
    path.write_bytes(b"\x89PNG\r\n\x1a\n" + chunk(b"IHDR", header)
                     + chunk(b"IDAT", zlib.compress(raw, 6)) + chunk(b"IEND", b""))
    return path
