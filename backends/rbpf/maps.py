"""Per-particle log-odds maps with copy-on-write tiles shared between particles.

Every particle's map is a table of references into one pool of ``T x T`` float32 tiles
(:class:`TileMaps`): ``tables[i, a, b]`` is the pool slot of tile ``(tile_row0 + a,
tile_col0 + b)`` of particle ``i``, or -1 for an untouched (all-unknown) tile. Resampling
copies table rows — tile *references* — never tiles. A particle copies a tile only when it
writes into one that another particle also references (``refcount > 1``): memory grows with
what the particles change, not with ``N`` full grids (Grisetti et al. 2007, section VI, share
map parts between particles through a tree; tiles are the array-friendly form of that).

With ``hit_means`` each cell also keeps the running mean of the hit end points that fell
into it, as gmapping's ``PointAccumulator`` does (its likelihood measures the distance to that
mean, not to the cell centre, so the map resolves walls below the cell size): ``means[u, i,
j]`` holds the mean's offset from the cell centre in cells (x, y, in units of
``1 / MEAN_SCALE``) and the hit count, as int16: 6 bytes per cell. The means live in tiles
of their own, shared and copied on write like the log-odds tiles (``mean_tables``,
``mean_refcount``), because most tiles a scan crosses get free space only: a free-space
write copies the tile's 4 bytes per cell of log-odds, and only a hit copies its means too
(edmonton at 50 m: 41 of the 257 tiles a scan crosses hold a hit end).

Beside each log-odds tile the pool keeps its occupancy packed one bit per cell
(``occupancy[t, i]`` bit ``j``: ``pool[t, i, j] > 0``), which the map update keeps in step
with the log-odds. The likelihood reads those bits instead of the log-odds, 128 bytes per
32 x 32 tile against 4 KiB, a row of its search window at once (docs/rbpf.md, "Speed
(session 13)").

Cells follow the world lattice of :mod:`toolkit.grid.spec` (cell ``floor(v / resolution)``,
rows are y), tile ``(row >> log2 T, col >> log2 T)``, and beams are traced with the line model
of :mod:`toolkit.grid.raycast` (the same cells as its kernels: fixed-point Bresenham, empty
counts on the way, the end cell occupied for a hit) with the log-odds update and clamping of
:mod:`toolkit.grid.logodds`.
"""

from __future__ import annotations

import numba
import numpy as np

from toolkit.grid import raycast
from toolkit.grid.logodds import LogOddsGrid
from toolkit.grid.spec import GridSpec

_RECIP = raycast.reciprocal_table()
#: Address space allocated up front for each tile pool (log-odds, means), bytes. ``np.zeros``
#: of that size is mapped without being touched: the OS backs a page at its first write, and
#: free slots are reused lowest first, so the reserve costs no memory until the tiles are
#: used. Growing a pool instead copies it, with the old and the new pool held at once
#: (edmonton at 50 m, one pool then: peak 925 MiB and 14.8 s from 256 slots, 744 MiB and
#: 12.5 s from 131,072; docs/rbpf.md).
POOL_RESERVE_BYTES = 1 << 30
#: Spare tiles kept around the area the particles can reach when the tables grow.
TABLE_MARGIN = 4
#: Hit counts stop here, so the running mean of a cell's hits forgets very old ones slowly.
MAX_HITS = 1000
#: Mean hit offsets (in cells, within +-0.5) are stored as int16 in units of 1 / MEAN_SCALE.
MEAN_SCALE = 60000.0
#: One stored unit of a mean hit offset, in cells (readers multiply: cheaper than dividing).
MEAN_UNIT = 1.0 / MEAN_SCALE


def occupancy_dtype(tile_size: int) -> type:
    """Integer type of one row of occupancy bits of a ``tile_size``-cell tile: signed, so
    that numba's bit operations with int64 stay integer."""
    if tile_size > 64:
        raise ValueError(f"tile_size {tile_size} exceeds the 64 bits of an occupancy row")
    return np.int32 if tile_size <= 32 else np.int64


@numba.njit(inline="always")
def _add_log_odds(pool, occupancy, t, i, j, delta, lo, hi):
    """Add ``delta`` to the log-odds of cell ``(i, j)`` of slot ``t``, clamped to ``[lo,
    hi]``, and flip the cell's occupancy bit where the sign test ``> 0`` changes."""
    old = pool[t, i, j]
    pool[t, i, j] = min(max(old + delta, lo), hi)
    if (old > 0.0) != (pool[t, i, j] > 0.0):
        occupancy[t, i] ^= np.int64(1) << j


@numba.njit(inline="always")
def _owned(refcount, table, ti, tj):
    """Whether tile ``(ti, tj)`` of one particle is its own (known, and no other particle
    references it). Tested inline before :func:`_own_tile`: with the copy inlined too, the
    walk over owned tiles took 12 times as long."""
    t = table[ti, tj]
    return t >= 0 and refcount[t] == 1


@numba.njit
def _own_tile(refcount, table, ti, tj, free, nf, sources):
    """Make tile ``(ti, tj)`` of one particle's ``table``, which is not its own
    (:func:`_owned`, tested by the caller), private (copy-on-write): an unknown tile gets a
    fresh slot to be zeroed, a shared one (``refcount > 1``) a fresh slot to be copied from
    the shared one. Only the references change here; the slot taken is ``free[nf - 1]``, and
    ``sources[nf - 1]`` records what to fill it from (-1: zeros) for
    :func:`fill_slots_kernel`. Returns the new ``nf``."""
    t = table[ti, tj]
    nf -= 1
    sources[nf] = t
    if t >= 0:
        refcount[t] -= 1
    refcount[free[nf]] = 1
    table[ti, tj] = free[nf]
    return nf


@numba.njit(cache=True, parallel=True)
def fill_slots_kernel(data, free, sources, lo, hi):  # pragma: no cover (jit)
    """Fill the slots ``free[lo:hi]`` that :func:`_own_tile` took, in parallel: zeros where
    ``sources`` is -1, else a copy of slot ``sources[i]``. The slots are distinct and free
    before, and every source is still referenced, so no slot is both read and written."""
    for i in numba.prange(lo, hi):
        d = data[free[i]].reshape(-1)
        if sources[i] < 0:
            d[:] = 0
        else:
            src = data[sources[i]].reshape(-1)
            for j in range(d.shape[0]):
                d[j] = src[j]


@numba.njit(inline="always")
def _scan_cells(poses, p, lx, ly, inv, rows, cols, ex, ey):
    """End cells ``rows, cols`` (B,) and end points ``ex, ey`` (cell units) of one scan from
    particle ``p``'s pose; returns the start cell and the cell bounding box."""
    px, py = poses[p, 0], poses[p, 1]
    c, s = np.cos(poses[p, 2]), np.sin(poses[p, 2])
    rs, cs = np.int64(np.floor(py * inv)), np.int64(np.floor(px * inv))
    rmin, rmax, cmin, cmax = rs, rs, cs, cs
    for j in range(lx.shape[0]):
        ex[j], ey[j] = (px + c * lx[j] - s * ly[j]) * inv, (py + s * lx[j] + c * ly[j]) * inv
        rows[j], cols[j] = np.int64(np.floor(ey[j])), np.int64(np.floor(ex[j]))
        rmin, rmax = min(rmin, rows[j]), max(rmax, rows[j])
        cmin, cmax = min(cmin, cols[j]), max(cmax, cols[j])
    return rs, cs, rmin, rmax, cmin, cmax


@numba.njit(inline="always")
def _walk(rs, cs, r, c, recip):
    """The fixed-point walk of :mod:`toolkit.grid.raycast` from cell ``(rs, cs)`` to ``(r, c)``:
    the row and column steps (±1), whether rows are the major axis, the major-axis length
    ``a`` and the minor-axis slope ``S`` (cell ``k`` is ``k`` major steps and ``(2**31 + k S)
    >> 32`` minor steps from the start)."""
    dr, dc = r - rs, c - cs
    ar, ac = abs(dr), abs(dc)
    a = max(ar, ac)
    return (1 - 2 * (dr < 0), 1 - 2 * (dc < 0), ar > ac, a,
            raycast._fixed_slope(a, min(ar, ac), recip))


@numba.njit(cache=True)
def own_tiles_kernel(refcount, tables, free, nf, sources, mean_refcount, mean_tables, mfree, nmf,
                     msources, use_means, tr0, tc0, bits, start, stop, poses, lx, ly, hit, inv,
                     recip):  # pragma: no cover (jit)
    """Make private (:func:`_own_tile`) every log-odds tile that the scan's beams from the
    poses of particles ``start .. stop - 1`` will write and, with ``use_means``, the means
    tile of every hit's end cell, without writing: the serial half of
    :meth:`TileMaps.integrate` (the slots it takes are filled after it, in parallel).

    A beam's cells are the fixed-point walk of :mod:`toolkit.grid.raycast` (major axis ``k =
    0 .. a``, minor offset ``(2**31 + k S) >> 32``). Within a run of ``k`` whose major cell
    stays in one tile, the minor offset moves monotonically by at most one per step, so the
    tiles the run touches are those from its first minor cell's to its last's: exactly the
    walk's tiles, found in ``a / T`` steps instead of ``a``. Stops before a particle whose
    scan could need more tiles than are free in either pool; returns ``(next particle, nf,
    nmf)``.
    """
    b = lx.shape[0]
    rows = np.empty(b, np.int64)
    cols = np.empty(b, np.int64)
    ex = np.empty(b)
    ey = np.empty(b)
    hits = np.count_nonzero(hit) if use_means else 0
    for p in range(start, stop):
        rs, cs, rmin, rmax, cmin, cmax = _scan_cells(poses, p, lx, ly, inv, rows, cols, ex, ey)
        need = ((rmax >> bits) - (rmin >> bits) + 1) * ((cmax >> bits) - (cmin >> bits) + 1)
        if need > nf or min(need, hits) > nmf:
            return p, nf, nmf
        table, mean_table = tables[p], mean_tables[p]
        for j in range(b):
            sr, sc, steep, a, slope = _walk(rs, cs, rows[j], cols[j], recip)
            v0, s_maj = (rs, sr) if steep else (cs, sc)
            u0, s_min = (cs, sc) if steep else (rs, sr)
            k0 = 0
            while k0 <= a:
                v = v0 + k0 * s_maj
                tile_v = v >> bits
                # last k whose major cell is still in tile tile_v
                left = ((tile_v + 1) << bits) - 1 - v if s_maj > 0 else v - (tile_v << bits)
                k1 = min(a, k0 + left)
                m0 = (raycast._HALF + k0 * slope) >> 32
                m1 = (raycast._HALF + k1 * slope) >> 32
                t_lo, t_hi = (u0 + m0 * s_min) >> bits, (u0 + m1 * s_min) >> bits
                if t_lo > t_hi:
                    t_lo, t_hi = t_hi, t_lo
                for tile_u in range(t_lo, t_hi + 1):
                    tr, tc = (tile_v, tile_u) if steep else (tile_u, tile_v)
                    ti, tj = tr - tr0, tc - tc0
                    if ti < 0 or tj < 0 or ti >= table.shape[0] or tj >= table.shape[1]:
                        raise IndexError("beam leaves the tile table (cover() too small)")
                    if not _owned(refcount, table, ti, tj):
                        nf = _own_tile(refcount, table, ti, tj, free, nf, sources)
                k0 = k1 + 1
            ti, tj = (rows[j] >> bits) - tr0, (cols[j] >> bits) - tc0  # the end cell, to be sure
            if not _owned(refcount, table, ti, tj):
                nf = _own_tile(refcount, table, ti, tj, free, nf, sources)
            if use_means and hit[j] and not _owned(mean_refcount, mean_table, ti, tj):
                nmf = _own_tile(mean_refcount, mean_table, ti, tj, mfree, nmf, msources)
    return stop, nf, nmf


@numba.njit(inline="always")
def _writable(refcount, table, tr0, tc0, bits, r, c, cur_i, cur_j, t):
    """Pool slot of cell ``(r, c)``'s tile, looked up only when the tile is not the last one
    ``(cur_i, cur_j)`` with slot ``t``: ``(slot, tile row, tile col)``, slot -1 if the tile is
    not the particle's own."""
    ti, tj = (r >> bits) - tr0, (c >> bits) - tc0
    if ti != cur_i or tj != cur_j:
        t = table[ti, tj] if _owned(refcount, table, ti, tj) else -1
    return t, ti, tj


@numba.njit(cache=True, parallel=True)
def write_scan_kernel(pool, occupancy, refcount, tables, means, mean_refcount, mean_tables,
                      use_means, tr0, tc0, bits, start, stop, poses, lx, ly, hit, inv, recip,
                      l_occ, l_free, lo, hi, unowned):  # pragma: no cover (jit)
    """Trace one scan from the pose of every particle ``start .. stop - 1`` into its map, in
    parallel over the particles: the tiles were made private by :func:`own_tiles_kernel`, so
    no two particles write the same tile. ``poses`` (N, 3), ``lx, ly, hit`` (B,) the beam end
    points (robot frame) and hit flags. A beam's walk (major axis ``k = 0 .. a``) updates its
    ``a`` free cells, then its end cell (the walk lands on it exactly), free or, for a hit,
    occupied; with ``use_means`` a hit also updates the running mean of its end cell's hits.
    The occupancy bits follow the log-odds (:func:`_add_log_odds`). ``unowned[p]`` is set
    where particle ``p`` met a log-odds or means tile that is not its own (a bug:
    :meth:`TileMaps.integrate` raises)."""
    mask = (1 << bits) - 1
    b = lx.shape[0]
    for p in numba.prange(start, stop):
        rows = np.empty(b, np.int64)
        cols = np.empty(b, np.int64)
        ex = np.empty(b)
        ey = np.empty(b)
        rs, cs, _, _, _, _ = _scan_cells(poses, p, lx, ly, inv, rows, cols, ex, ey)
        table = tables[p]
        cur_i, cur_j, t = -1, -1, -1
        for j in range(b):
            sr, sc, steep, a, slope = _walk(rs, cs, rows[j], cols[j], recip)
            dr_k, dc_k = (sr, 0) if steep else (0, sc)  # per major step
            dr_m, dc_m = (0, sc) if steep else (sr, 0)  # per minor step
            acc = raycast._HALF
            ok = True
            for k in range(a):
                m = acc >> 32
                r, cc = rs + k * dr_k + m * dr_m, cs + k * dc_k + m * dc_m
                t, cur_i, cur_j = _writable(refcount, table, tr0, tc0, bits, r, cc, cur_i,
                                            cur_j, t)
                if t < 0:
                    ok = False
                    break
                _add_log_odds(pool, occupancy, t, r & mask, cc & mask, l_free, lo, hi)
                acc += slope
            r, cc = rows[j], cols[j]
            if ok:
                t, cur_i, cur_j = _writable(refcount, table, tr0, tc0, bits, r, cc, cur_i,
                                            cur_j, t)
                ok = t >= 0
            if not ok:
                unowned[p] = True
                cur_i, cur_j = -1, -1
                continue
            _add_log_odds(pool, occupancy, t, r & mask, cc & mask,
                          l_occ if hit[j] else l_free, lo, hi)
            if use_means and hit[j]:
                u = mean_tables[p, cur_i, cur_j]
                if u < 0 or mean_refcount[u] != 1:
                    unowned[p] = True
                    continue
                cell = means[u, r & mask, cc & mask]
                count = min(np.int64(cell[2]) + 1, MAX_HITS)
                mx, my = cell[0] * MEAN_UNIT, cell[1] * MEAN_UNIT
                mx += (min(max(ex[j] - cc - 0.5, -0.5), 0.5) - mx) / count
                my += (min(max(ey[j] - r - 0.5, -0.5), 0.5) - my) / count
                cell[0] = np.int16(np.rint(mx * MEAN_SCALE))
                cell[1] = np.int16(np.rint(my * MEAN_SCALE))
                cell[2] = np.int16(count)


def _extended(array: np.ndarray, rows: int) -> np.ndarray:
    """``array`` followed by zero rows up to ``rows`` rows."""
    out = np.zeros((rows,) + array.shape[1:], array.dtype)
    out[:len(array)] = array
    return out


class SlotPool:
    """Tiles of one kind (log-odds or hit means) shared between particles by reference.

    ``data[u]`` is slot ``u``'s tile, ``refcount[u]`` the references to it, ``tables[i, a,
    b]`` the slot of particle ``i``'s tile ``(a, b)`` (-1: none), ``free[:n_free]`` the
    unreferenced slots, the lowest last (taken first), and ``sources[k]`` what the slot
    ``free[k]`` is to be filled from once taken (:func:`_own_tile`). With ``occupancy``,
    ``occupancy[u]`` (T,) packs one bit per cell of slot ``u``'s tile, set where the cell
    is above 0 (:func:`occupancy_dtype`); it is copied and zeroed with the tile.
    """

    def __init__(self, n: int, tile_shape: tuple[int, ...], dtype: type,
                 capacity: int | None = None, occupancy: bool = False):
        if capacity is None:  # POOL_RESERVE_BYTES worth of tiles
            capacity = POOL_RESERVE_BYTES // (np.dtype(dtype).itemsize * int(np.prod(tile_shape)))
        self.data = np.zeros((capacity,) + tile_shape, dtype)
        self.occupancy = (np.zeros((capacity, tile_shape[0]), occupancy_dtype(tile_shape[1]))
                          if occupancy else None)
        self.refcount = np.zeros(capacity, np.int32)
        self.tables = np.full((n, 1, 1), -1, np.int32)
        self.free = np.arange(capacity - 1, -1, -1, dtype=np.int64)
        self.n_free = capacity
        self.sources = np.empty(capacity, np.int64)

    @property
    def tile_bytes(self) -> int:
        """Bytes of one tile, with its occupancy bits."""
        bits = 0 if self.occupancy is None else self.occupancy[0].nbytes
        return self.data[0].nbytes + bits

    def fill(self, lo: int, hi: int) -> None:
        """Zero or copy the slots ``free[lo:hi]`` taken by :func:`_own_tile`, bits too."""
        fill_slots_kernel(self.data, self.free, self.sources, lo, hi)
        if self.occupancy is not None:
            fill_slots_kernel(self.occupancy, self.free, self.sources, lo, hi)

    def grow(self, extra: int) -> None:
        """At least ``extra`` more slots (the pool doubles at least)."""
        cap = len(self.data)
        new_cap = max(2 * cap, cap + extra)
        self.data = _extended(self.data, new_cap)
        if self.occupancy is not None:
            self.occupancy = _extended(self.occupancy, new_cap)
        self.refcount = _extended(self.refcount, new_cap)
        self.refresh_free()

    def refresh_free(self) -> None:
        """Rebuild the free list from the reference counts."""
        self.free = np.flatnonzero(self.refcount == 0)[::-1].astype(np.int64)
        self.n_free = len(self.free)
        if len(self.sources) < self.n_free:
            self.sources = np.empty(len(self.data), np.int64)

    def refresh_refcounts(self) -> None:
        """Recount the references to every slot and rebuild the free list."""
        used = self.tables[self.tables >= 0]
        self.refcount = np.bincount(used, minlength=len(self.data)).astype(np.int32)
        self.refresh_free()

    def widen(self, shape: tuple[int, int], a: int, b: int) -> None:
        """Tables of ``shape`` (rows, cols) holding the old ones at offset ``(a, b)``."""
        _, h, w = self.tables.shape
        tables = np.full((len(self.tables),) + shape, -1, np.int32)
        tables[:, a:a + h, b:b + w] = self.tables
        self.tables = tables

    def distinct(self) -> int:
        """Slots referenced by at least one particle."""
        return int(np.count_nonzero(self.refcount))

    def referenced(self) -> int:
        """References over all particles (what N unshared maps would hold)."""
        return int(np.count_nonzero(self.tables >= 0))


class TileMaps:
    """The maps of N particles: a :class:`SlotPool` of log-odds tiles (``cells``) and, with
    ``hit_means``, one of mean-hit tiles (``hits``; without, it keeps one slot and 1 x 1
    tables, which the kernels do not read).

    Parameters
    ----------
    n : int
        Number of particles.
    resolution : float
        Cell size, m.
    tile_size : int
        Tile side in cells, a power of two.
    l_occ, l_free, l_clamp : float
        Log-odds update and clamping (see :class:`toolkit.grid.logodds.LogOddsGrid`).
    hit_means : bool
        Keep each cell's mean hit point (gmapping); 6 more bytes per cell of a tile with a hit.
    capacity : int, optional
        Slots of each pool allocated up front (default: :data:`POOL_RESERVE_BYTES` worth);
        a pool doubles when they run out.
    """

    def __init__(self, n: int, resolution: float, tile_size: int = 32, l_occ: float = 0.85,
                 l_free: float = -0.4, l_clamp: float = 5.0, capacity: int | None = None,
                 hit_means: bool = False):
        if tile_size & (tile_size - 1):
            raise ValueError("tile_size must be a power of two")
        self.resolution, self.tile_size = resolution, tile_size
        self.bits = tile_size.bit_length() - 1
        self.l_occ, self.l_free, self.l_clamp = l_occ, l_free, l_clamp
        self.hit_means = hit_means
        self.cells = SlotPool(n, (tile_size, tile_size), np.float32, capacity, occupancy=True)
        self.hits = SlotPool(n, (tile_size, tile_size, 3), np.int16,
                             capacity if hit_means else 1)
        self.tile_row0 = self.tile_col0 = 0

    # The arrays the kernels take.
    pool = property(lambda self: self.cells.data, doc="Log-odds tiles (slots, T, T) float32.")
    occupancy = property(lambda self: self.cells.occupancy,
                         doc="Occupancy bits of the log-odds tiles (slots, T), one row each.")
    refcount = property(lambda self: self.cells.refcount, doc="References per log-odds slot.")
    tables = property(lambda self: self.cells.tables, doc="Log-odds slots (N, rows, cols).")
    means = property(lambda self: self.hits.data, doc="Mean-hit tiles (slots, T, T, 3) int16.")
    mean_tables = property(lambda self: self.hits.tables, doc="Mean-hit slots (N, rows, cols).")

    @property
    def n(self) -> int:
        """Number of particles."""
        return self.tables.shape[0]

    def tile_of(self, xy: np.ndarray) -> np.ndarray:
        """Tile ``(row, col)`` of world points, shape (..., 2) int64."""
        cells = np.floor(np.asarray(xy)[..., ::-1] * (1.0 / self.resolution)).astype(np.int64)
        return cells >> self.bits

    def cover(self, lo_xy: np.ndarray, hi_xy: np.ndarray) -> None:
        """Grow every table to cover the box ``lo_xy .. hi_xy`` (world, m), with a margin."""
        (r_lo, c_lo), (r_hi, c_hi) = self.tile_of(lo_xy), self.tile_of(hi_xy)
        _, h, w = self.tables.shape
        if (r_lo >= self.tile_row0 and c_lo >= self.tile_col0 and
                r_hi < self.tile_row0 + h and c_hi < self.tile_col0 + w):
            return
        r0 = min(self.tile_row0, r_lo - TABLE_MARGIN)
        c0 = min(self.tile_col0, c_lo - TABLE_MARGIN)
        r1 = max(self.tile_row0 + h, r_hi + 1 + TABLE_MARGIN)
        c1 = max(self.tile_col0 + w, c_hi + 1 + TABLE_MARGIN)
        for pool in self._pools():  # without means, the kernels never read the hits' table
            pool.widen((r1 - r0, c1 - c0), self.tile_row0 - r0, self.tile_col0 - c0)
        self.tile_row0, self.tile_col0 = r0, c0

    def integrate(self, poses: np.ndarray, local: np.ndarray, hit: np.ndarray,
                  only: int | None = None) -> None:
        """Add one scan, seen from each particle's pose, to that particle's map.

        Parameters
        ----------
        poses : ndarray, shape (N, 3)
            One pose per particle, world frame.
        local : ndarray, shape (B, 2)
            Beam end points in the robot frame, m (no-returns cut to free-space rays).
        hit : ndarray of bool, shape (B,)
        only : int, optional
            Update this particle's map alone (``poses`` still holds all N).
        """
        if len(poses) != self.n:
            raise ValueError(f"{len(poses)} poses for {self.n} particles")
        # A beam reaches its range in any world direction, not just its robot-frame x or y.
        reach = np.hypot(local[:, 0], local[:, 1]).max(initial=0.0) + 2 * self.resolution
        self.cover(poses[:, :2].min(axis=0) - reach, poses[:, :2].max(axis=0) + reach)
        poses = np.ascontiguousarray(poses, dtype=np.float64)
        lx, ly = np.ascontiguousarray(local[:, 0]), np.ascontiguousarray(local[:, 1])
        hit = np.ascontiguousarray(hit, dtype=np.bool_)
        first, stop = (0, self.n) if only is None else (only, only + 1)
        start = first
        cells, hits = self.cells, self.hits
        while start < stop:  # serial: copy-on-write of every tile the scan will write
            before = cells.n_free, hits.n_free
            start, cells.n_free, hits.n_free = own_tiles_kernel(
                cells.refcount, cells.tables, cells.free, cells.n_free, cells.sources,
                hits.refcount, hits.tables, hits.free, hits.n_free, hits.sources,
                self.hit_means, self.tile_row0, self.tile_col0, self.bits, start, stop, poses,
                lx, ly, hit, 1.0 / self.resolution, _RECIP)
            for pool, n_free in zip(self._pools(), before):
                pool.fill(pool.n_free, n_free)
            if start < stop:  # a table's size is more than one particle's scan can need
                for pool in self._pools():
                    if pool.n_free < self.tables[0].size:
                        pool.grow(self.tables[0].size)
        unowned = np.zeros(self.n, np.bool_)
        write_scan_kernel(cells.data, cells.occupancy, cells.refcount, cells.tables, hits.data,
                          hits.refcount, hits.tables, self.hit_means, self.tile_row0,
                          self.tile_col0, self.bits, first, stop, poses, lx, ly, hit,
                          1.0 / self.resolution, _RECIP, self.l_occ, self.l_free,
                          -self.l_clamp, self.l_clamp, unowned)
        if unowned.any():
            raise RuntimeError(f"particles {np.flatnonzero(unowned)} met a tile they do not own")

    def resample(self, indices: np.ndarray) -> None:
        """Particle ``i`` takes the map of particle ``indices[i]``: references are copied."""
        for pool in self._pools():
            pool.tables = pool.tables[np.asarray(indices)]
        self.refresh_refcounts()

    def refresh_refcounts(self) -> None:
        """Recount the references to every slot of the pools and rebuild the free lists."""
        for pool in self._pools():
            pool.refresh_refcounts()

    def distinct_tiles(self) -> int:
        """Log-odds tiles referenced by at least one particle."""
        return self.cells.distinct()

    def referenced_tiles(self) -> int:
        """Log-odds tile references over all particles (what N unshared maps would hold)."""
        return self.cells.referenced()

    def held_bytes(self) -> int:
        """Bytes of the tiles held (log-odds and means), each shared tile counted once."""
        return sum(p.distinct() * p.tile_bytes for p in self._pools())

    def unshared_bytes(self) -> int:
        """Bytes that N unshared maps of the same tiles would hold."""
        return sum(p.referenced() * p.tile_bytes for p in self._pools())

    def _pools(self) -> tuple[SlotPool, ...]:
        return (self.cells, self.hits) if self.hit_means else (self.cells,)

    def occupied_points(self, i: int, center_xy: np.ndarray, radius: float) -> np.ndarray:
        """Particle ``i``'s occupied cells (log-odds > 0) within the square of half-width
        ``radius`` around ``center_xy`` (world, m), shape (K, 2): their mean hit points with
        ``hit_means``, else their centres."""
        inv = 1.0 / self.resolution
        (cx, cy), r = np.asarray(center_xy, dtype=float), float(radius)
        return occupied_kernel(self.pool, self.means, self.hit_means, self.tables[i],
                               self.mean_tables[i], self.tile_row0, self.tile_col0,
                               self.bits, int(np.floor((cy - r) * inv)),
                               int(np.floor((cy + r) * inv)), int(np.floor((cx - r) * inv)),
                               int(np.floor((cx + r) * inv)), self.resolution, 0.0)

    def grid(self, i: int) -> LogOddsGrid:
        """Particle ``i``'s map as a dense :class:`~toolkit.grid.logodds.LogOddsGrid`."""
        t = self.tile_size
        table = self.tables[i]
        h, w = table.shape
        dense = np.zeros((h * t, w * t), np.float32)
        for a, b in zip(*np.nonzero(table >= 0)):
            dense[a * t:(a + 1) * t, b * t:(b + 1) * t] = self.pool[table[a, b]]
        res = self.resolution
        spec = GridSpec(res, (self.tile_col0 * t * res, self.tile_row0 * t * res), dense.shape)
        return LogOddsGrid(spec, dense, l_occ=self.l_occ, l_free=self.l_free,
                           l_min=-self.l_clamp, l_max=self.l_clamp)


@numba.njit(cache=True)
def occupied_kernel(pool, means, use_means, table, mean_table, tr0, tc0, bits, r_lo, r_hi, c_lo,
                    c_hi, res, threshold):  # pragma: no cover (jit)
    """Centres (or, with ``use_means``, mean hit points) (K, 2) of the cells of one particle's
    map with log-odds above ``threshold`` in rows ``r_lo .. r_hi``, columns ``c_lo .. c_hi``
    (inclusive, world cells)."""
    size = 1 << bits
    ti_lo, ti_hi = max((r_lo >> bits) - tr0, 0), min((r_hi >> bits) - tr0, table.shape[0] - 1)
    tj_lo, tj_hi = max((c_lo >> bits) - tc0, 0), min((c_hi >> bits) - tc0, table.shape[1] - 1)
    count = 0
    for ti in range(ti_lo, ti_hi + 1):
        for tj in range(tj_lo, tj_hi + 1):
            t = table[ti, tj]
            if t >= 0:
                count += np.count_nonzero(pool[t] > threshold)
    out = np.empty((count, 2))
    k = 0
    for ti in range(ti_lo, ti_hi + 1):
        for tj in range(tj_lo, tj_hi + 1):
            t, u = table[ti, tj], mean_table[ti, tj] if use_means else -1
            if t < 0:
                continue
            row0, col0 = (ti + tr0) << bits, (tj + tc0) << bits
            for i in range(size):
                r = row0 + i
                if r < r_lo or r > r_hi:
                    continue
                for j in range(size):
                    cc = col0 + j
                    if cc < c_lo or cc > c_hi or pool[t, i, j] <= threshold:
                        continue
                    mx = my = 0.0
                    if use_means and u >= 0:
                        mx, my = means[u, i, j, 0] * MEAN_UNIT, means[u, i, j, 1] * MEAN_UNIT
                    out[k, 0], out[k, 1] = (cc + 0.5 + mx) * res, (r + 0.5 + my) * res
                    k += 1
    return out[:k]
