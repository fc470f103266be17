"""Scan likelihood of poses against particle maps, gmapping's hill climbing, the overlap measure.

The model is gmapping's beam end point model (Grisetti et al., T-RO 2007, section V; the
``ScanMatcher::score`` / ``likelihoodAndScore`` of its code, ``scanmatcher.h``): for the end
point ``e`` of each hit, look in the ``(2k + 1)²`` cells around ``e``'s cell for an occupied
cell (log-odds > 0), and take the squared distance ``d²`` from ``e`` to the nearest such
cell's mean hit point (gmapping's ``cell.mean()``; the cell centre when the maps keep no
means). With ``free_check`` the cell one step back along the beam must not be occupied as
well (see ``RbpfConfig.free_check`` for why gmapping's code rarely applies that test).

- **Weights** (``likelihoodAndScore``'s ``l``): a beam adds ``-d² / (2 sigma²)`` to the
  log-likelihood, and ``-d_null² / (2 sigma²)`` when no cell is found. gmapping charges
  ``nullLikelihood / lsigma = -0.5 / lsigma`` there, which is ``d_null² = 0.5`` m² in these
  units; a smaller ``d_null²`` (such as the worst in-window distance) is a truncated field.
- **Hill climbing** (``ScanMatcher::optimize``) maximises gmapping's score ``s = sum over
  found beams of exp(-d² / match_sigma)`` (``match_score="gmapping"``), or minimises the
  capped sum of ``d²`` (``"distance"``).

Every kernel scores a batch of poses, each against the map of its own particle, in one numba
call, in parallel over the poses (``numba.prange``; each pose is independent, so results do
not depend on the threads).
"""

from __future__ import annotations

import numba
import numpy as np

from backends.rbpf.maps import MEAN_UNIT, TileMaps


#: Batches of fewer poses are scored on one thread: starting the threads costs more than
#: it saves there (the firefly's N - 1 poses per iteration ran 15x slower in parallel with
#: 2 cores under load).
PARALLEL_MIN_POSES = 64


@numba.njit(inline="always")
def _occupied(occupancy, table, tr0, tc0, bits, mask, r, c):
    """Whether cell ``(r, c)`` is occupied (log-odds > 0), from its tile's occupancy bits;
    False outside the known tiles."""
    ti, tj = (r >> bits) - tr0, (c >> bits) - tc0
    if ti < 0 or tj < 0 or ti >= table.shape[0] or tj >= table.shape[1]:
        return False
    t = table[ti, tj]
    if t < 0:
        return False
    return (np.int64(occupancy[t, r & mask]) >> (c & mask)) & 1 == 1


@numba.njit(inline="always")
def _tile(table, tr0, tc0, bits, r, c):
    """Pool slot of the tile holding cell ``(r, c)``, -1 if unknown or outside the table."""
    ti, tj = (r >> bits) - tr0, (c >> bits) - tc0
    if ti < 0 or tj < 0 or ti >= table.shape[0] or tj >= table.shape[1]:
        return -1
    return table[ti, tj]


@numba.njit(inline="always")
def _cell_point(means, use_means, u, i, j, r, c, res):
    """World point of cell ``(r, c)`` (means slot ``u``, in-tile ``(i, j)``): its mean hit, or
    its centre without means (``u < 0``)."""
    if use_means and u >= 0:
        return ((c + 0.5 + means[u, i, j, 0] * MEAN_UNIT) * res,
                (r + 0.5 + means[u, i, j, 1] * MEAN_UNIT) * res)
    return (c + 0.5) * res, (r + 0.5) * res


@numba.njit(inline="always")
def _beam_d2(occupancy, means, use_means, table, mean_table, tr0, tc0, bits, mask, ex, ey, fx,
             fy, inv, res, k, null_d2, free_check):
    """Squared distance from end point ``(ex, ey)`` to the nearest qualifying occupied cell
    (``null_d2`` if none); with ``free_check``, the cell at ``(fx, fy)`` (one step back along
    the beam), shifted like the candidate, must not be occupied. Cells are read from the
    occupancy bits (:class:`~backends.rbpf.maps.TileMaps`), a row of the window at once."""
    r, c = np.int64(np.floor(ey * inv)), np.int64(np.floor(ex * inv))
    fr = fc = np.int64(0)  # without the free check the window is the kernel's alone
    if free_check:
        fr, fc = np.int64(np.floor(fy * inv)) - r, np.int64(np.floor(fx * inv)) - c
    best = null_d2
    r_lo, r_hi = r - k + min(fr, 0), r + k + max(fr, 0)
    c_lo, c_hi = c - k + min(fc, 0), c + k + max(fc, 0)
    if (r_lo >> bits) == (r_hi >> bits) and (c_lo >> bits) == (c_hi >> bits):
        t = _tile(table, tr0, tc0, bits, r, c)  # fast path: the window lies in one tile
        if t < 0:
            return best
        u = -2  # the means slot, looked up at the first occupied cell
        j0 = (c - k) & mask
        for dr in range(-k, k + 1):
            i = (r + dr) & mask
            row = np.int64(occupancy[t, i]) >> j0
            if row & ((np.int64(1) << (2 * k + 1)) - 1) == 0:
                continue
            for dc in range(-k, k + 1):
                j = j0 + k + dc
                if (row >> (k + dc)) & 1 == 0 or (
                        free_check and (np.int64(occupancy[t, i + fr]) >> (j + fc)) & 1 == 1):
                    continue
                if use_means and u == -2:
                    u = _tile(mean_table, tr0, tc0, bits, r, c)
                cx, cy = _cell_point(means, use_means, u, i, j, r + dr, c + dc, res)
                best = min(best, (ex - cx) ** 2 + (ey - cy) ** 2)
        return best
    for dr in range(-k, k + 1):
        for dc in range(-k, k + 1):
            if not _occupied(occupancy, table, tr0, tc0, bits, mask, r + dr, c + dc):
                continue
            if free_check and _occupied(occupancy, table, tr0, tc0, bits, mask, r + dr + fr,
                                        c + dc + fc):
                continue
            u = _tile(mean_table, tr0, tc0, bits, r + dr, c + dc) if use_means else -1
            cx, cy = _cell_point(means, use_means, u, (r + dr) & mask, (c + dc) & mask, r + dr,
                                 c + dc, res)
            best = min(best, (ex - cx) ** 2 + (ey - cy) ** 2)
    return best


@numba.njit(inline="always")
def _score_one(occupancy, means, use_means, table, mean_table, tr0, tc0, bits, mask, x, y, t,
               bx, by, ux, uy, inv, res, k, null_d2, free_check, match_sigma, bound=np.inf):
    """One pose: ``(sum of capped d², matched beams, gmapping's score sum exp(-d² /
    match_sigma) over the matched beams)``; the score is 0 for ``match_sigma <= 0``.

    The sum stops at the first beam where it reaches ``bound`` (then the result is ``(inf,
    0, 0)``): every term is >= 0, so the full sum could not fall below the bound either."""
    c, s = np.cos(t), np.sin(t)
    total = 0.0
    matched = 0
    score = 0.0
    for j in range(bx.shape[0]):
        if total >= bound:
            return np.inf, 0, 0.0
        ex, ey = x + c * bx[j] - s * by[j], y + s * bx[j] + c * by[j]
        fx = fy = 0.0
        if free_check:
            fx = ex - res * (c * ux[j] - s * uy[j])
            fy = ey - res * (s * ux[j] + c * uy[j])
        d2 = _beam_d2(occupancy, means, use_means, table, mean_table, tr0, tc0, bits, mask, ex,
                      ey, fx, fy, inv, res, k, null_d2, free_check)
        total += d2
        if d2 < null_d2:
            matched += 1
            if match_sigma > 0.0:
                score += np.exp(-d2 / match_sigma)
    return total, matched, score


@numba.njit(cache=True, parallel=True)
def score_kernel(occupancy, means, use_means, tables, mean_tables, tr0, tc0, bits, owners, poses,
                 bx, by, ux, uy, inv, res, k, null_d2, free_check, match_sigma, out_d2,
                 out_matched, out_score):  # pragma: no cover (jit)
    """:func:`_score_one` of each pose ``m`` against map ``owners[m]``."""
    mask = (1 << bits) - 1
    for m in numba.prange(poses.shape[0]):
        out_d2[m], out_matched[m], out_score[m] = _score_one(
            occupancy, means, use_means, tables[owners[m]], mean_tables[owners[m]], tr0, tc0,
            bits, mask, poses[m, 0], poses[m, 1], poses[m, 2], bx, by, ux, uy, inv, res, k,
            null_d2, free_check, match_sigma)


@numba.njit(cache=True)
def score_kernel_serial(occupancy, means, use_means, tables, mean_tables, tr0, tc0, bits, owners,
                        poses, bx, by, ux, uy, inv, res, k, null_d2, free_check, match_sigma,
                        out_d2, out_matched, out_score):  # pragma: no cover (jit)
    """:func:`score_kernel` on one thread, for small batches."""
    mask = (1 << bits) - 1
    for m in range(poses.shape[0]):
        out_d2[m], out_matched[m], out_score[m] = _score_one(
            occupancy, means, use_means, tables[owners[m]], mean_tables[owners[m]], tr0, tc0,
            bits, mask, poses[m, 0], poses[m, 1], poses[m, 2], bx, by, ux, uy, inv, res, k,
            null_d2, free_check, match_sigma)


@numba.njit(inline="always")
def _climb_cost(total, score, score_mode):
    """What the hill climber minimises: the capped ``sum d²`` or minus gmapping's score."""
    return -score if score_mode == 1 else total


@numba.njit(inline="always")
def _scan_bound(ncost, penalty):
    """A bound ``b`` on the scan cost ``v`` such that ``v >= b`` implies ``v + penalty >=
    ncost`` in floating point (``v + penalty`` rises with ``v``), so a partial sum that
    reaches ``b`` cannot make the move."""
    b = ncost - penalty
    while b + penalty < ncost:
        b = np.nextafter(b, np.inf)
    return b


@numba.njit(cache=True, parallel=True)
def hill_climb_kernel(occupancy, means, use_means, tables, mean_tables, tr0, tc0, bits, starts,
                      bx, by, ux, uy, inv, res, k, null_d2, free_check, match_sigma, score_mode,
                      poll_best, step_xy, step_t, refinements, centres, prior, out, out_d2,
                      out_matched, out_evals):  # pragma: no cover (jit)
    """gmapping's ``ScanMatcher::optimize``, a compass search: from each start, try the moves
    ±x, ±y, ±theta of the current step and take the best that lowers the cost
    (``poll_best``, gmapping), or the first that does, polling from the last successful move
    (fewer evaluations, but it keeps sliding one way along a corridor); when none does,
    halve the steps, ``refinements`` times. The move back to the pose just left is not
    scored again (it cost more, which is why it was left), so with ``poll_best`` a climb of
    ``m`` moves costs ``1 + 6 (refinements + 1) + 5 m`` evaluations (at most 400). The cost
    is :func:`_climb_cost` plus the prior ``sum_a prior[a] e_a²``, ``e`` the pose minus
    ``centres[p]`` in the frame of ``centres[p]`` (all-zero ``prior``: the scan alone);
    ``out_d2`` is the capped ``sum d²`` at the result. With the distance score a move's sum
    stops once it reaches the cost to beat (:func:`_scan_bound`): the same climb, faster
    (docs/rbpf.md, "Speed (session 9)")."""
    mask = (1 << bits) - 1
    for p in numba.prange(starts.shape[0]):
        table, mean_table = tables[p], mean_tables[p]
        x, y, t = starts[p, 0], starts[p, 1], starts[p, 2]
        gx, gy, gt = centres[p, 0], centres[p, 1], centres[p, 2]
        gc, gs = np.cos(gt), np.sin(gt)
        scan, matched, score = _score_one(occupancy, means, use_means, table, mean_table, tr0,
                                          tc0, bits, mask, x, y, t, bx, by, ux, uy, inv, res, k,
                                          null_d2, free_check, match_sigma)
        ex, ey = gc * (x - gx) + gs * (y - gy), -gs * (x - gx) + gc * (y - gy)
        et = (t - gt + np.pi) % (2 * np.pi) - np.pi
        best = _climb_cost(scan, score, score_mode) + (
            prior[0] * ex * ex + prior[1] * ey * ey + prior[2] * et * et)
        evals = 1
        sxy, st = step_xy, step_t
        done, last, back = 0, 0, -1
        while done <= refinements and evals < 400:
            moved = False
            nx, ny, nt, ncost, nscan, nmatched, nmove = x, y, t, best, scan, matched, last
            for i in range(6):
                d = (last + i) % 6
                if d == back:  # the pose just left, at the same step: known to cost more
                    continue
                cx = x + sxy * ((d == 0) - (d == 1))
                cy = y + sxy * ((d == 2) - (d == 3))
                ct = t + st * ((d == 4) - (d == 5))
                ex = gc * (cx - gx) + gs * (cy - gy)
                ey = -gs * (cx - gx) + gc * (cy - gy)
                et = (ct - gt + np.pi) % (2 * np.pi) - np.pi
                penalty = prior[0] * ex * ex + prior[1] * ey * ey + prior[2] * et * et
                # A move is taken only if its cost beats ncost; the distance score's sum of
                # d² can stop once it is that high (the gmapping score only ever falls).
                bound = _scan_bound(ncost, penalty) if score_mode == 0 else np.inf
                v, mt, sc = _score_one(occupancy, means, use_means, table, mean_table, tr0, tc0,
                                       bits, mask, cx, cy, ct, bx, by, ux, uy, inv, res, k,
                                       null_d2, free_check, match_sigma, bound)
                total = _climb_cost(v, sc, score_mode) + penalty
                evals += 1
                if total < ncost:
                    nx, ny, nt, ncost, nscan, nmatched, nmove = cx, cy, ct, total, v, mt, d
                    moved = True
                    if not poll_best:
                        break
            if moved:
                x, y, t, best, scan, matched, last = nx, ny, nt, ncost, nscan, nmatched, nmove
                back = nmove ^ 1  # 0 <-> 1, 2 <-> 3, 4 <-> 5
            else:
                sxy, st = sxy / 2, st / 2
                done += 1
                back = -1
        out[p, 0], out[p, 1], out[p, 2] = x, y, t
        out_d2[p], out_matched[p], out_evals[p] = scan, matched, evals


@numba.njit(cache=True)
def overlap_kernel(occupancy, table, tr0, tc0, bits, pose, bx, by, inv, res,
                   radius):  # pragma: no cover (jit)
    """Sum over end points of the distance to the nearest occupied cell centre (capped).

    The cells are searched in square rings of growing half-width ``q`` round the end point's
    cell. A cell of ring ``q`` lies at least ``(q - 1/2) res`` from the end point, so the
    search stops once the nearest found is that close: the result of the full
    ``(2 radius + 1)²`` window, at a fraction of its reads."""
    mask = (1 << bits) - 1
    c, s = np.cos(pose[2]), np.sin(pose[2])
    cap2 = (radius * res) ** 2
    total = 0.0
    for j in range(bx.shape[0]):
        ex = pose[0] + c * bx[j] - s * by[j]
        ey = pose[1] + s * bx[j] + c * by[j]
        r, cc = np.int64(np.floor(ey * inv)), np.int64(np.floor(ex * inv))
        best = cap2
        for q in range(radius + 1):
            if q > 0 and best <= ((q - 0.5) * res) ** 2:
                break
            for dr in range(-q, q + 1):
                edge = dr == -q or dr == q
                for dc in range(-q, q + 1, 1 if edge else 2 * q):
                    if _occupied(occupancy, table, tr0, tc0, bits, mask, r + dr, cc + dc):
                        d2 = ((ex - (cc + dc + 0.5) * res) ** 2
                              + (ey - (r + dr + 0.5) * res) ** 2)
                        best = min(best, d2)
        total += np.sqrt(best)
    return total


class ScanModel:
    """One scan's hits prepared for scoring against :class:`~backends.rbpf.maps.TileMaps`.

    Parameters
    ----------
    points : ndarray, shape (M, 2)
        Hit end points in the robot frame, m.
    maps : TileMaps
    sigma : float
        Std of the end point distance, m.
    kernel : int
        Search half-width k, cells.
    unmatched_d2 : float or None
        ``d_null²`` of the weights, m²; None: the worst in-window distance
        ``2 ((k + 1/2) resolution)²``.
    free_check : bool
        Also require the cell one step back along the beam not to be occupied.
    match_score : {"distance", "gmapping"}
        What :meth:`hill_climb` optimises (module docstring).
    match_sigma : float
        gmapping's score ``exp(-d² / match_sigma)``, m².
    poll_best : bool
        :meth:`hill_climb` takes the best improving move (gmapping), not the first.
    """

    def __init__(self, points: np.ndarray, maps: TileMaps, sigma: float, kernel: int,
                 unmatched_d2: float | None = None, free_check: bool = False,
                 match_score: str = "distance", match_sigma: float = 0.05,
                 poll_best: bool = False):
        self.maps, self.kernel = maps, kernel
        self.bx = np.ascontiguousarray(points[:, 0], dtype=np.float64)
        self.by = np.ascontiguousarray(points[:, 1], dtype=np.float64)
        norm = np.maximum(np.hypot(self.bx, self.by), 1e-9)
        self.ux, self.uy = self.bx / norm, self.by / norm
        res = maps.resolution
        self.null_d2 = (2.0 * ((kernel + 0.5) * res) ** 2 if unmatched_d2 is None
                        else float(unmatched_d2))
        self.free_check, self.match_sigma, self.poll_best = free_check, match_sigma, poll_best
        if match_score not in ("distance", "gmapping"):
            raise ValueError(f"match_score must be 'distance' or 'gmapping', not {match_score!r}")
        self.score_mode = 1 if match_score == "gmapping" else 0
        self.inv_2s2 = 1.0 / (2.0 * sigma * sigma)
        self.evaluations = 0
        self.match_evaluations = 0

    def __len__(self) -> int:
        return len(self.bx)

    def _args(self):
        m = self.maps
        return (m.occupancy, m.means, m.hit_means, m.tables, m.mean_tables, m.tile_row0,
                m.tile_col0, m.bits)

    def log_likelihood(self, poses: np.ndarray, owners: np.ndarray
                       ) -> tuple[np.ndarray, np.ndarray]:
        """``log p(z | m_owner, x)`` of each pose, and its number of matched beams.

        Parameters
        ----------
        poses : ndarray, shape (M, 3)
        owners : ndarray of int, shape (M,)
            Particle whose map scores each pose.

        Returns
        -------
        log_likelihood : ndarray, shape (M,)
            ``-sum_j min(d_j², d_null²) / (2 sigma²)``.
        matched : ndarray of int, shape (M,)
        """
        log_likelihood, matched, _ = self._evaluate(poses, owners, self.null_d2, 0.0)
        return log_likelihood, matched

    def scores(self, poses: np.ndarray, owners: np.ndarray, null_d2: float | None = None
               ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """:meth:`log_likelihood`, the matched beams and gmapping's score of each pose.

        ``null_d2`` (default: the model's ``d_null²``) sets which beams count as matched.

        Returns
        -------
        log_likelihood : ndarray, shape (M,)
        matched : ndarray of int, shape (M,)
        score : ndarray, shape (M,)
            ``sum over matched beams of exp(-d² / match_sigma)`` (``ScanMatcher::score``).
        """
        return self._evaluate(poses, owners, self.null_d2 if null_d2 is None else null_d2,
                              self.match_sigma)

    def _evaluate(self, poses: np.ndarray, owners: np.ndarray, null_d2: float,
                  match_sigma: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        poses = np.ascontiguousarray(poses, dtype=np.float64)
        d2, matched = np.empty(len(poses)), np.empty(len(poses), np.int64)
        score = np.empty(len(poses))
        res = self.maps.resolution
        kernel = score_kernel if len(poses) >= PARALLEL_MIN_POSES else score_kernel_serial
        kernel(*self._args(), np.ascontiguousarray(owners, dtype=np.int64), poses,
               self.bx, self.by, self.ux, self.uy, 1.0 / res, res, self.kernel,
               float(null_d2), self.free_check, float(match_sigma), d2, matched, score)
        self.evaluations += len(poses)
        return -d2 * self.inv_2s2, matched, score

    def climb_null_d2(self, kernel: int) -> float:
        """``d_null²`` of :meth:`hill_climb` with search half-width ``kernel``: the worst
        in-window distance for the distance score; for gmapping's, at least the model's, so
        that every beam with an occupied cell in its window counts."""
        window_d2 = 2.0 * ((kernel + 0.5) * self.maps.resolution) ** 2
        return max(self.null_d2, window_d2) if self.score_mode == 1 else window_d2

    def hill_climb(self, starts: np.ndarray, step_xy: float, step_theta: float,
                   refinements: int, kernel: int | None = None,
                   centres: np.ndarray | None = None, prior_variance: np.ndarray | None = None
                   ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Scan-match every particle ``i`` from ``starts[i]`` against its own map.

        ``kernel`` (default: the model's) widens the search for occupied cells, which widens
        the basin of the match: a coarse pass with a wide kernel, then a fine one.
        ``centres`` (N, 3) and ``prior_variance`` (3,) add a Gaussian prior: the climb
        maximises ``log p(z | m, x) - sum_a e_a² / (2 prior_variance[a])``, ``e`` the pose
        minus the centre in the centre's frame (the odometry prediction: the mode of
        ``p(z | m, x) p(x | x', u)``; distance score only). The returned log-likelihood is
        the scan's alone, as :meth:`log_likelihood` with the climb's ``d_null²``: the
        worst in-window distance for the distance score, the model's for gmapping's (every
        beam with an occupied cell in its window counts, as in gmapping's ``score``).

        Returns
        -------
        poses : ndarray, shape (N, 3)
        log_likelihood : ndarray, shape (N,)
        matched : ndarray of int, shape (N,)
        """
        n = len(starts)
        out, d2, matched = np.empty((n, 3)), np.empty(n), np.empty(n, np.int64)
        evals = np.empty(n, np.int64)
        res = self.maps.resolution
        k = self.kernel if kernel is None else kernel
        null_d2 = self.climb_null_d2(k)
        starts = np.ascontiguousarray(starts, dtype=np.float64)
        if centres is None or prior_variance is None:
            centres, weight = starts, np.zeros(3)
        elif self.score_mode == 1:
            raise ValueError("a motion prior needs the distance score (match_score='distance')")
        else:  # in units of the kernel's cost, sum d²: log-likelihood / inv_2s2
            weight = 0.5 / (np.asarray(prior_variance, dtype=float) * self.inv_2s2)
        hill_climb_kernel(*self._args(), starts, self.bx, self.by, self.ux, self.uy, 1.0 / res,
                          res, k, null_d2, self.free_check,
                          self.match_sigma if self.score_mode == 1 else 0.0, self.score_mode,
                          self.poll_best, step_xy, step_theta, refinements,
                          np.ascontiguousarray(centres, dtype=np.float64), weight, out, d2,
                          matched, evals)
        self.match_evaluations += int(evals.sum())
        return out, -d2 * self.inv_2s2, matched

    def overlap(self, pose: np.ndarray, owner: int, radius: int) -> float:
        """The paper's overlap measure (section IV): sum over the hits of the distance to the
        nearest occupied cell of ``owner``'s map, each capped at ``radius`` cells, m."""
        m = self.maps
        return float(overlap_kernel(m.occupancy, m.tables[owner], m.tile_row0, m.tile_col0, m.bits,
                                    np.asarray(pose, dtype=np.float64), self.bx, self.by,
                                    1.0 / m.resolution, m.resolution, radius))
