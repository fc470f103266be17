"""Settings of the ``ekf`` backend (EKF-SLAM with point landmarks).

The formulation is the standard one (Thrun, Burgard & Fox, *Probabilistic Robotics*, ch. 10;
Dissanayake et al., IEEE T-RA 17(3), 2001; Neira & Tardós, IEEE T-RA 17(6), 2001 for JCBB).
None of the papers here fixes these values; the defaults are marked with where they come from.
"""

from __future__ import annotations

from typing import Literal

from pydantic import Field

from toolkit.landmarks.config import LandmarkFilterConfig


class EkfConfig(LandmarkFilterConfig):
    """EKF-SLAM on filterpy's ExtendedKalmanFilter, with landmark management."""

    new_landmark_probability: float = Field(
        0.9999, gt=0, lt=1, description="An unpaired observation starts a (tentative) landmark "
        "only if it lies outside this χ² gate of every landmark; between the two gates it is "
        "ambiguous and dropped (Neira & Tardós 2001).")
    confirm_after: int = Field(
        3, ge=1, description="A tentative landmark enters the state after this many sightings "
        "(1: at once). Not used with known ids.")
    tentative_timeout: int = Field(
        50, ge=1, description="A tentative landmark not seen again for this many steps is "
        "forgotten.")
    remove_unreliable: bool = Field(
        True, description="Remove young landmarks that are predicted in view but not seen: a "
        "quality counter gains 1 per sighting and loses miss_penalty per miss; a landmark with "
        "fewer than keep_after sightings is removed when it drops below 0 (Dissanayake et al. "
        "2001). Not used with known ids.")
    miss_penalty: float = Field(
        0.5, ge=0, description="Quality lost per predicted-but-unseen step.")
    keep_after: int = Field(10, ge=1, description="Sightings after which a landmark is kept.")
    update: Literal["filterpy", "sparse"] = Field(
        "filterpy", description="'filterpy': ExtendedKalmanFilter.update (Joseph form, O(n³) in "
        "the state size n); 'sparse': the same gain with P - K S Kᵀ through the touched columns, "
        "O(n²) (docs/landmark-slam.md measures both).")
    storage: Literal["rebuild", "preallocate"] = Field(
        "rebuild", description="How the filterpy state grows: a new filter of the new size per "
        "augmentation, or one filter with room for 'capacity' landmarks (docs/landmark-slam.md "
        "measures both).")
    capacity: int = Field(500, ge=1, description="Landmark slots of storage 'preallocate'.")
