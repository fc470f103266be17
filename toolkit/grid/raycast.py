"""Numba ray-casting kernels shared by every grid-based part of slamkit.

The line model (one convention for every kernel here)
-----------------------------------------------------
A beam runs from the robot's cell ``(r0, c0)`` to its end cell ``(r1, c1)``, both
``floor(v * (1 / resolution))`` on the world lattice (:mod:`toolkit.grid.spec`), the end
point being ``x + cos(t) lx - sin(t) ly``, ``y + sin(t) lx + cos(t) ly``
(:func:`_end_point`). With ``a = max(|dc|, |dr|)`` (the major axis) and ``b`` the other, the
beam visits the ``a + 1`` cells ``k = 0 .. a``: ``k`` steps along the major axis and
``floor((2 k b + a) / (2 a))`` along the minor one (Bresenham, ties rounded away from the
start). Cells ``k = 0 .. a - 1`` — the robot's cell included — get one *empty* count; the
end cell ``k = a`` gets one *occupied* count if the beam is a hit, else one empty count. A
beam that ends in the robot's cell (``a = 0``) only counts its end cell.

This is the paper's "simple line model", cell centre to cell centre: an 8-connected line,
which can step diagonally between two cells that the true beam crosses a corner of. So a
beam can slip through a wall drawn as a diagonal staircase of cells without an empty count
there; rotated (drifted) maps lose a little MC1 that way. An exact traversal (every cell
the segment crosses) would count about ``a + b`` cells instead of ``a``.

Two implementations of that model:

* :func:`plain_kernel` — the reference: a textbook incremental Bresenham per beam into two
  2D arrays, single-threaded.
* :func:`trace_scans` — the fast one: end cells of a whole scan computed in one vectorised
  loop, flat indices, the minor-axis position taken from a 32.32 fixed-point accumulator
  (no data-dependent branch per cell), empties in one flat int32 array and hits in another,
  touched and hit bounding boxes tracked on the way. It gives the same cells as the plain
  kernel exactly (see :func:`_fixed_slope`).

No fastmath anywhere a coordinate is computed: both kernels must round every end point
identically.
"""

from __future__ import annotations

import numba
import numpy as np

#: Beams whose major-axis length is below this use the reciprocal table in the fast kernel.
RECIP_LIMIT = 1290
#: Fixed-point one half (32 fractional bits).
_HALF = np.int64(1) << np.int64(31)
_BIG = np.int64(1) << np.int64(40)


def reciprocal_table() -> np.ndarray:
    """``ceil(2**32 / a)`` for ``a = 0 .. RECIP_LIMIT - 1`` (entry 0 unused), int64."""
    a = np.arange(RECIP_LIMIT, dtype=np.int64)
    out = np.zeros(RECIP_LIMIT, dtype=np.int64)
    out[1:] = -((-(np.int64(1) << 32)) // a[1:])
    return out


def empty_box() -> np.ndarray:
    """A box array (int64, 8) holding no cell: touched then hit ``(rmin, rmax, cmin, cmax)``."""
    return np.array([_BIG, -_BIG, _BIG, -_BIG] * 2, dtype=np.int64)


@numba.njit(inline="always")
def reset_box(box):  # pragma: no cover (jit)
    """Make ``box`` (8,) hold no cell, in place (see :func:`empty_box`)."""
    for half in (0, 4):
        box[half], box[half + 1], box[half + 2], box[half + 3] = _BIG, -_BIG, _BIG, -_BIG


@numba.njit(inline="always")
def _lattice(v, inv):  # pragma: no cover (jit)
    return np.int64(np.floor(v * inv))


@numba.njit(inline="always")
def _end_point(px, py, c, s, lx, ly):  # pragma: no cover (jit)
    return px + c * lx - s * ly, py + s * lx + c * ly


@numba.njit(cache=True)
def plain_kernel(poses, local, hit, inv, row0, col0, occupied, empty):  # pragma: no cover (jit)
    """Reference kernel: trace every beam of every scan into 2D ``occupied`` / ``empty``.

    ``poses`` (N, 3), ``local`` (N, B, 2), ``hit`` (N, B); ``row0, col0`` the lattice index
    of cell (0, 0). The grid must hold every cell traversed.
    """
    n, b = hit.shape
    for k in range(n):
        px, py = poses[k, 0], poses[k, 1]
        c, s = np.cos(poses[k, 2]), np.sin(poses[k, 2])
        r0 = _lattice(py, inv) - row0
        c0 = _lattice(px, inv) - col0
        for j in range(b):
            ex, ey = _end_point(px, py, c, s, local[k, j, 0], local[k, j, 1])
            r1 = _lattice(ey, inv) - row0
            c1 = _lattice(ex, inv) - col0
            dr, dc = r1 - r0, c1 - c0
            sr = 1 if dr >= 0 else -1
            sc = 1 if dc >= 0 else -1
            ar, ac = abs(dr), abs(dc)
            r, cc = r0, c0
            if ac >= ar:
                err = ac
                for _ in range(ac):
                    empty[r, cc] += 1
                    cc += sc
                    err += 2 * ar
                    if err >= 2 * ac:
                        err -= 2 * ac
                        r += sr
            else:
                err = ar
                for _ in range(ar):
                    empty[r, cc] += 1
                    r += sr
                    err += 2 * ac
                    if err >= 2 * ar:
                        err -= 2 * ar
                        cc += sc
            if hit[k, j]:
                occupied[r1, c1] += 1
            else:
                empty[r1, c1] += 1


@numba.njit(inline="always")
def _fixed_slope(a, b, recip):  # pragma: no cover (jit)
    """``S`` with ``(k S + 2**31) >> 32 == floor((2 k b + a) / (2 a))`` for ``0 <= k <= a``.

    ``S = b ceil(2**32 / a)`` exceeds ``2**32 b / a`` by less than ``a``, so after ``k <= a``
    steps the accumulated excess is below ``a**2 / 2**32 < 1 / (2 a)`` (``a < 1290``): it never
    reaches the next multiple of ``1 / (2 a)``, which is where the exact value can next cross an
    integer. Longer beams use the exact ceiling, excess below ``k / 2**32``.
    """
    if a < recip.shape[0]:
        return b * recip[a]
    return ((b << 32) + a - 1) // a


@numba.njit(cache=True, boundscheck=False)
def trace_scans(poses, lx, ly, hit, inv, row0, col0, width, recip, k_from, k_to, emp, occ,
                box):  # pragma: no cover (jit)
    """Fast kernel: trace scans ``k_from .. k_to - 1`` into flat ``emp`` / ``occ`` (H * W).

    ``lx, ly`` (N, B) are the beam end points in the robot frame (split for vectorised
    loads). ``box`` (8,) int64 is updated in place: touched ``rmin, rmax, cmin, cmax`` (robot
    and end cells, grid coordinates), then the same for hit end cells. Indices are unsigned
    so that numba skips its negative-index wrap-around: the grid must hold every cell.
    """
    b = hit.shape[1]
    rows = np.empty(b, np.int64)
    cols = np.empty(b, np.int64)
    for k in range(k_from, k_to):
        px, py = poses[k, 0], poses[k, 1]
        c, s = np.cos(poses[k, 2]), np.sin(poses[k, 2])
        rs = _lattice(py, inv) - row0
        cs = _lattice(px, inv) - col0
        for j in range(b):
            ex, ey = _end_point(px, py, c, s, lx[k, j], ly[k, j])
            rows[j] = _lattice(ey, inv) - row0
            cols[j] = _lattice(ex, inv) - col0
        _update_box(box, rows, cols, hit[k], rs, cs)
        start = rs * width + cs
        for j in range(b):
            dr = rows[j] - rs
            dc = cols[j] - cs
            sr = width - 2 * width * (dr < 0)
            sc = 1 - 2 * (dc < 0)
            ar, ac = abs(dr), abs(dc)
            steep = ar > ac
            a = max(ar, ac)
            slope = _fixed_slope(a, min(ar, ac), recip)
            s_maj = sr if steep else sc
            s_min = sc if steep else sr
            pos = np.uint64(start)
            acc = _HALF
            for _ in range(a):
                emp[pos + np.uint64((acc >> 32) * s_min)] += 1
                pos += np.uint64(s_maj)
                acc += slope
            end = np.uint64(rows[j] * width + cols[j])
            if hit[k, j]:
                occ[end] += 1
            else:
                emp[end] += 1


@numba.njit(inline="always")
def _update_box(box, rows, cols, hit, rs, cs):  # pragma: no cover (jit)
    """Grow ``box`` by the robot cell, the end cells and (second half) the hit end cells;
    written as selects so that the loop vectorises."""
    rmin, rmax, cmin, cmax = rs, rs, cs, cs
    hr0, hr1, hc0, hc1 = _BIG, -_BIG, _BIG, -_BIG
    for j in range(rows.shape[0]):
        r, c, h = rows[j], cols[j], hit[j]
        rmin, rmax = min(rmin, r), max(rmax, r)
        cmin, cmax = min(cmin, c), max(cmax, c)
        hr0, hr1 = min(hr0, r if h else _BIG), max(hr1, r if h else -_BIG)
        hc0, hc1 = min(hc0, c if h else _BIG), max(hc1, c if h else -_BIG)
    box[0], box[1] = min(box[0], rmin), max(box[1], rmax)
    box[2], box[3] = min(box[2], cmin), max(box[3], cmax)
    box[4], box[5] = min(box[4], hr0), max(box[5], hr1)
    box[6], box[7] = min(box[6], hc0), max(box[7], hc1)


@numba.njit(cache=True, boundscheck=False)
def reduce_and_clear(emp, occ, width, box):  # pragma: no cover (jit)
    """``(MC1, n_occupied)`` over the touched box of flat ``emp`` / ``occ``, zeroing it."""
    mc1 = 0
    n_occ = 0
    if box[1] < box[0]:
        return mc1, n_occ
    for r in range(box[0], box[1] + 1):
        base = r * width
        for i in range(base + box[2], base + box[3] + 1):
            o = occ[i]
            e = emp[i]
            mc1 += min(o, e)
            n_occ += o > 0
            occ[i] = 0
            emp[i] = 0
    return mc1, n_occ


@numba.njit(inline="always")
def box_area(box):  # pragma: no cover (jit)
    """Inclusive area in cells of the hit box of ``box`` (MC2); 0 without a hit."""
    if box[5] < box[4]:
        return 0
    return (box[5] - box[4] + 1) * (box[7] - box[6] + 1)


@numba.njit(cache=True, boundscheck=False)
def log_odds_kernel(poses, local, hit, inv, row0, col0, width, recip, log_odds, l_occ, l_free,
                    l_min, l_max):  # pragma: no cover (jit)
    """Add every beam of every scan to flat float32 ``log_odds`` (H * W), clamping after each
    update to ``[l_min, l_max]``.

    Same cells as :func:`plain_kernel`, in scan and beam order; traversed cells get
    ``l_free``, the end cell ``l_occ`` for a hit, else ``l_free``.
    """
    n, b = hit.shape
    for k in range(n):
        px, py = poses[k, 0], poses[k, 1]
        c, s = np.cos(poses[k, 2]), np.sin(poses[k, 2])
        rs = _lattice(py, inv) - row0
        cs = _lattice(px, inv) - col0
        start = rs * width + cs
        for j in range(b):
            ex, ey = _end_point(px, py, c, s, local[k, j, 0], local[k, j, 1])
            r1 = _lattice(ey, inv) - row0
            c1 = _lattice(ex, inv) - col0
            dr, dc = r1 - rs, c1 - cs
            sr = width - 2 * width * (dr < 0)
            sc = 1 - 2 * (dc < 0)
            ar, ac = abs(dr), abs(dc)
            if ac >= ar:
                a, s_maj, s_min, slope = ac, sc, sr, _fixed_slope(ac, ar, recip)
            else:
                a, s_maj, s_min, slope = ar, sr, sc, _fixed_slope(ar, ac, recip)
            pos = np.uint64(start)
            acc = _HALF
            for _ in range(a):
                i = pos + np.uint64((acc >> 32) * s_min)
                log_odds[i] = min(max(log_odds[i] + l_free, l_min), l_max)
                pos += np.uint64(s_maj)
                acc += slope
            end = np.uint64(r1 * width + c1)
            update = l_occ if hit[k, j] else l_free
            log_odds[end] = min(max(log_odds[end] + update, l_min), l_max)


@numba.njit(cache=True)
def end_cells(poses, local, inv):  # pragma: no cover (jit)
    """Lattice ``(row, col)`` bounds ``(rmin, rmax, cmin, cmax)`` of all robot and end cells."""
    box = np.array([_BIG, -_BIG, _BIG, -_BIG], dtype=np.int64)
    n, b = local.shape[0], local.shape[1]
    for k in range(n):
        px, py = poses[k, 0], poses[k, 1]
        c, s = np.cos(poses[k, 2]), np.sin(poses[k, 2])
        for j in range(-1, b):
            if j < 0:
                r, cc = _lattice(py, inv), _lattice(px, inv)
            else:
                ex, ey = _end_point(px, py, c, s, local[k, j, 0], local[k, j, 1])
                r, cc = _lattice(ey, inv), _lattice(ex, inv)
            box[0], box[1] = min(box[0], r), max(box[1], r)
            box[2], box[3] = min(box[2], cc), max(box[3], cc)
    return box
