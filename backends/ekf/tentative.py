"""Tentative landmarks: candidates kept outside the EKF state until seen often enough.

Delayed initialisation against clutter (Dissanayake et al., IEEE T-RA 17(3), 2001, section
V: a feature enters the map only after repeated, consistent observations): a candidate is a
world position with a covariance; a new observation whose position falls inside the χ² gate
of a candidate counts as another sighting of it.
"""

from __future__ import annotations

import numpy as np

from toolkit.landmarks.association import mahalanobis_sq, nearest_neighbour


class TentativeLandmarks:
    """Candidates with their last position, covariance, sighting count and last step.

    Parameters
    ----------
    confirm_after : int
        Sightings that make a candidate a landmark.
    timeout : int
        Steps without a sighting after which a candidate is forgotten.
    threshold : float
        χ² gate for pairing an observation with a candidate.
    """

    def __init__(self, confirm_after: int, timeout: int, threshold: float):
        self.confirm_after, self.timeout, self.threshold = confirm_after, timeout, threshold
        self.xy = np.zeros((0, 2))
        self.cov = np.zeros((0, 2, 2))
        self.count = np.zeros(0, dtype=np.int64)
        self.last = np.zeros(0, dtype=np.int64)

    def __len__(self) -> int:
        return len(self.count)

    def observe(self, step: int, xy: np.ndarray, cov: np.ndarray) -> np.ndarray:
        """Count sightings at ``step`` and return which observations confirm a candidate.

        Parameters
        ----------
        step : int
        xy : ndarray, shape (M, 2)
            World positions of the unpaired observations, metres.
        cov : ndarray, shape (M, 2, 2)
            Their covariances (pose and measurement uncertainty), m².

        Returns
        -------
        ndarray of bool, shape (M,)
            Observations whose candidate reached ``confirm_after`` (those candidates are
            removed: the caller adds the landmarks to the state).
        """
        self._expire(step)
        d2 = mahalanobis_sq(xy[:, None, :] - self.xy[None, :, :], cov[:, None] + self.cov[None])
        pairs = nearest_neighbour(d2.reshape(len(xy), len(self)), self.threshold)
        confirmed = np.zeros(len(xy), dtype=bool)
        seen = pairs >= 0
        j = pairs[seen]
        self.count[j] += 1
        self.last[j] = step
        self.xy[j], self.cov[j] = xy[seen], cov[seen]
        confirmed[seen] = self.count[j] >= self.confirm_after
        self._drop(j[self.count[j] >= self.confirm_after])
        fresh = ~seen
        if self.confirm_after <= 1:
            confirmed |= fresh
        else:
            self._append(xy[fresh], cov[fresh], step)
        return confirmed

    def _append(self, xy: np.ndarray, cov: np.ndarray, step: int) -> None:
        self.xy = np.concatenate([self.xy, xy])
        self.cov = np.concatenate([self.cov, cov])
        self.count = np.concatenate([self.count, np.ones(len(xy), dtype=np.int64)])
        self.last = np.concatenate([self.last, np.full(len(xy), step, dtype=np.int64)])

    def _expire(self, step: int) -> None:
        self._drop(np.flatnonzero(step - self.last > self.timeout))

    def _drop(self, indices: np.ndarray) -> None:
        keep = np.ones(len(self), dtype=bool)
        keep[indices] = False
        self.xy, self.cov = self.xy[keep], self.cov[keep]
        self.count, self.last = self.count[keep], self.last[keep]
