"""Segmenting the odometry and turning chromosomes into candidate trajectories.

Duckett, section III (iii): the trajectory is divided into M << N segments and a solution is
the vector ``[dd_1, da_1, ..., dd_M, da_M]`` of correction factors applied to the measured
distances ``delta_j`` and rotations ``alpha_j`` of the steps ``j`` of each segment ``k``.
Chromosomes are stored interleaved like that vector: gene ``2k`` is ``dd_k``, gene ``2k + 1``
is ``da_k``. Everything here is vectorised over the population (no Python loop per step).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from toolkit import se2

ROTATION_MODES = ("multiplicative", "additive")


@dataclass(frozen=True)
class Segmentation:
    """Which segment each odometry increment belongs to.

    Attributes
    ----------
    index : ndarray of int, shape (N - 1,)
        Segment ``k`` of increment ``j``, in ``0 .. count - 1``, non-decreasing.
    count : int
        Number of segments M (each holds at least one increment).
    step_lengths : ndarray, shape (N - 1,)
        Distance ``delta_j = |(dx_j, dy_j)|`` of each increment, metres.
    lengths : ndarray, shape (M,)
        Odometry travel within each segment, metres.
    """

    index: np.ndarray
    count: int
    step_lengths: np.ndarray
    lengths: np.ndarray

    @property
    def genes(self) -> int:
        """Chromosome length 2M."""
        return 2 * self.count


def segment_odometry(odometry: np.ndarray, segment_length: float = 3.0) -> Segmentation:
    """Cut the odometry into segments of ``segment_length`` metres of travel (section IV.A).

    Increment ``j`` belongs to segment ``floor(s_j / segment_length)``, ``s_j`` being the
    odometry distance travelled before it; segments a single long step skips are dropped, so
    every segment holds at least one increment (and every gene has an effect). Rotations in
    place join the segment of the travel so far.

    Parameters
    ----------
    odometry : ndarray, shape (N - 1, 3)
        Increments ``(dx, dy, dtheta)`` in the frame of the step they start from.
    segment_length : float
        Metres of odometry travel per segment (paper: 3 m).

    Returns
    -------
    Segmentation
        With ``count == 1`` for a log shorter than one segment, and ``count == 0`` for a log
        with no increments.
    """
    odometry = np.asarray(odometry, dtype=float).reshape(-1, 3)
    step_lengths = np.hypot(odometry[:, 0], odometry[:, 1])
    before = np.concatenate([[0.0], np.cumsum(step_lengths)[:-1]])[: len(step_lengths)]
    raw = np.floor(before / segment_length).astype(np.int64)
    _, index = np.unique(raw, return_inverse=True)
    index = index.reshape(-1).astype(np.int64)
    count = int(index.max()) + 1 if len(index) else 0
    lengths = np.bincount(index, weights=step_lengths, minlength=count)
    return Segmentation(index=index, count=count, step_lengths=step_lengths, lengths=lengths)


def gene_bounds(count: int, distance_bound: float, rotation_bound: float) -> np.ndarray:
    """Half-widths of the gene ranges, interleaved ``[d, a, d, a, ...]``, shape (2 count,)."""
    return np.tile([distance_bound, rotation_bound], count).astype(float)


def corrected_increments(
    odometry: np.ndarray, segmentation: Segmentation, chromosomes: np.ndarray,
    rotation_mode: str = "multiplicative",
) -> np.ndarray:
    """Apply correction factors to the odometry increments (section III (ii)–(iii)).

    ``delta'_j = delta_j (1 + dd_k)``: the translation ``(dx, dy)`` of each increment ``j`` of
    segment ``k`` is scaled by ``1 + dd_k``. The rotation becomes
    ``alpha'_j = alpha_j (1 + da_k)`` (``"multiplicative"``, the paper) or
    ``alpha'_j = alpha_j + da_k delta_j`` (``"additive"``: ``da_k`` in rad/m).

    Parameters
    ----------
    odometry : ndarray, shape (N - 1, 3)
    segmentation : Segmentation
        Of ``odometry``.
    chromosomes : ndarray, shape (P, 2M) or (2M,)
        Interleaved ``[dd_1, da_1, ..., dd_M, da_M]`` per string.
    rotation_mode : {"multiplicative", "additive"}

    Returns
    -------
    ndarray, shape (P, N - 1, 3) (or (N - 1, 3) for one chromosome)
    """
    if rotation_mode not in ROTATION_MODES:
        raise ValueError(f"rotation_mode must be one of {ROTATION_MODES}, got {rotation_mode!r}")
    chrom = np.asarray(chromosomes, dtype=float)
    single = chrom.ndim == 1
    chrom = chrom.reshape(-1, segmentation.genes)
    dd = chrom[:, 0::2][:, segmentation.index]  # (P, N - 1)
    da = chrom[:, 1::2][:, segmentation.index]
    odometry = np.asarray(odometry, dtype=float)
    out = np.empty((len(chrom), len(odometry), 3))
    out[..., 0] = odometry[:, 0] * (1.0 + dd)
    out[..., 1] = odometry[:, 1] * (1.0 + dd)
    if rotation_mode == "multiplicative":
        out[..., 2] = odometry[:, 2] * (1.0 + da)
    else:
        out[..., 2] = odometry[:, 2] + da * segmentation.step_lengths
    return out[0] if single else out


def chain_population(start: np.ndarray, increments: np.ndarray) -> np.ndarray:
    """Chain increments into trajectories, batched: :func:`toolkit.se2.chain` for P strings.

    Same arithmetic as ``se2.chain`` (headings by cumulative sum, positions by cumulative sums
    of the rotated steps), so zero corrections give the dead reckoning bit for bit.

    Parameters
    ----------
    start : ndarray, shape (3,)
        Pose of step 0.
    increments : ndarray, shape (P, N - 1, 3)

    Returns
    -------
    ndarray, shape (P, N, 3)
    """
    start = np.asarray(start, dtype=float)
    inc = np.asarray(increments, dtype=float)
    p, n = inc.shape[0], inc.shape[1] + 1
    theta = np.empty((p, n))
    theta[:, 0] = start[2]
    theta[:, 1:] = start[2] + np.cumsum(inc[..., 2], axis=1)
    c, s = np.cos(theta[:, :-1]), np.sin(theta[:, :-1])
    poses = np.empty((p, n, 3))
    poses[:, 0, :2] = start[:2]
    poses[:, 1:, 0] = start[0] + np.cumsum(c * inc[..., 0] - s * inc[..., 1], axis=1)
    poses[:, 1:, 1] = start[1] + np.cumsum(s * inc[..., 0] + c * inc[..., 1], axis=1)
    poses[..., 2] = se2.wrap_angle(theta)
    return poses


def candidate_trajectories(
    odometry: np.ndarray, start: np.ndarray, segmentation: Segmentation,
    chromosomes: np.ndarray, rotation_mode: str = "multiplicative",
) -> np.ndarray:
    """The trajectory each chromosome encodes, shape (P, N, 3), chained from ``start``."""
    chrom = np.asarray(chromosomes, dtype=float).reshape(-1, segmentation.genes)
    inc = corrected_increments(odometry, segmentation, chrom, rotation_mode)
    return chain_population(start, inc)


def fit_corrections(
    odometry: np.ndarray, increments: np.ndarray, segmentation: Segmentation,
    rotation_mode: str = "multiplicative",
) -> np.ndarray:
    """Least-squares inverse of :func:`corrected_increments`: the chromosome that best maps
    ``odometry`` onto ``increments`` (e.g. the reference's), shape (2M,).

    Per segment, ``dd_k = sum(delta_j delta'_j) / sum(delta_j^2) - 1``; rotations
    ``da_k = sum(alpha_j alpha'_j) / sum(alpha_j^2) - 1`` (multiplicative) or
    ``da_k = sum(delta_j (alpha'_j - alpha_j)) / sum(delta_j^2)`` (additive). A segment with
    no travel (or no rotation) gets 0. Exact when ``increments`` came from
    :func:`corrected_increments` (with non-negative ``1 + dd``).
    """
    odometry = np.asarray(odometry, dtype=float)
    increments = np.asarray(increments, dtype=float)
    idx, m = segmentation.index, segmentation.count
    d, d_new = segmentation.step_lengths, np.hypot(increments[:, 0], increments[:, 1])
    a, a_new = odometry[:, 2], increments[:, 2]

    def ratio(num, den):
        num, den = np.bincount(idx, num, m), np.bincount(idx, den, m)
        return np.divide(num, den, out=np.zeros(m), where=den > 0)

    chrom = np.empty(2 * m)
    chrom[0::2] = np.where(np.bincount(idx, d * d, m) > 0, ratio(d * d_new, d * d) - 1.0, 0.0)
    if rotation_mode == "multiplicative":
        chrom[1::2] = np.where(np.bincount(idx, a * a, m) > 0, ratio(a * a_new, a * a) - 1.0, 0.0)
    elif rotation_mode == "additive":
        chrom[1::2] = ratio(d * (a_new - a), d * d)
    else:
        raise ValueError(f"rotation_mode must be one of {ROTATION_MODES}, got {rotation_mode!r}")
    return chrom
