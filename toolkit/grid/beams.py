"""Beam end points in the robot frame, subsampled and cut, ready for the ray-casting kernels."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from toolkit.types import Scans


@dataclass(frozen=True, eq=False)
class Beams:
    """Beam end points of every scan in the robot frame, and which of them are hits.

    Attributes
    ----------
    local : ndarray, shape (N, B', 2)
        End point ``(x, y)`` of each kept beam in the robot frame, metres, at most
        ``range_cut`` from the robot. Read-only, C-contiguous float64.
    hit : ndarray of bool, shape (N, B')
        True only for a real return at most ``range_cut`` away. No-return beams
        (``>= max_range``) and beams longer than ``range_cut`` are False: the kernels trace
        them as free space up to ``range_cut`` and never count them as hits. Read-only.
    range_cut : float
        Metres.
    beam_step : int
        Every ``beam_step``-th beam was kept, starting at beam 0.
    """

    local: np.ndarray
    hit: np.ndarray
    range_cut: float = np.inf
    beam_step: int = 1

    def __post_init__(self) -> None:
        local = np.ascontiguousarray(self.local, dtype=np.float64)
        hit = np.ascontiguousarray(self.hit, dtype=np.bool_)
        if local.ndim != 3 or local.shape[2] != 2 or hit.shape != local.shape[:2]:
            raise ValueError(f"beams need local (N, B, 2) and hit (N, B), got {local.shape} "
                             f"and {hit.shape}")
        if not np.all(np.isfinite(local)):
            raise ValueError("beam end points must be finite (cut no-return beams first)")
        local.flags.writeable = False
        hit.flags.writeable = False
        object.__setattr__(self, "local", local)
        object.__setattr__(self, "hit", hit)

    @property
    def n_scans(self) -> int:
        """Number of scans N."""
        return self.local.shape[0]

    @property
    def beams_per_scan(self) -> int:
        """Number of kept beams B' per scan."""
        return self.local.shape[1]

    def reach(self) -> float:
        """Longest beam, metres (0 without beams)."""
        return float(np.sqrt((self.local ** 2).sum(axis=2)).max()) if self.local.size else 0.0


def prepare_beams(scans: Scans, beam_step: int = 5, range_cut: float = 8.0) -> Beams:
    """Subsample and cut the beams of ``scans`` for the grid kernels.

    Parameters
    ----------
    scans : Scans
        Ranges (N, B), beam angles (B,), no-return value ``max_range``.
    beam_step : int
        Keep beams ``0, beam_step, 2 beam_step, ...`` of every scan (the Duckett paper keeps
        1 of every 5).
    range_cut : float
        Metres. A return within ``range_cut`` is a hit at its range; a no-return beam or a
        longer return becomes a free-space beam of length ``min(range_cut, max_range)``.

    Returns
    -------
    Beams
    """
    if int(beam_step) < 1:
        raise ValueError(f"beam_step must be >= 1, got {beam_step}")
    if not range_cut > 0.0:
        raise ValueError(f"range_cut must be positive, got {range_cut}")
    ranges = np.asarray(scans.ranges, dtype=float)[:, :: int(beam_step)]
    angles = np.asarray(scans.angles, dtype=float)[:: int(beam_step)]
    returned = ranges < scans.max_range
    hit = returned & (ranges <= range_cut)
    length = np.where(hit, ranges, min(float(range_cut), float(scans.max_range)))
    local = np.stack([length * np.cos(angles), length * np.sin(angles)], axis=-1)
    return Beams(local, hit, float(range_cut), int(beam_step))
