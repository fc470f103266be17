"""Settings of the ``fastslam`` backend.

FastSLAM 1.0: Montemerlo, Thrun, Koller & Wegbreit, AAAI 2002 (100 particles in their
Victoria Park experiment, section 5). FastSLAM 2.0: Montemerlo, Thrun, Koller & Wegbreit,
"FastSLAM 2.0: an improved particle filtering algorithm for SLAM ...", IJCAI 2003. Values
neither paper gives are marked "not in the papers".
"""

from __future__ import annotations

from typing import Literal

from pydantic import Field

from toolkit.landmarks.config import LandmarkFilterConfig


class FastSlamConfig(LandmarkFilterConfig):
    """FastSLAM 1.0 / 2.0 with per-particle data association."""

    association: Literal["known", "nearest"] = Field(
        "nearest", description="'known': the observations' landmark ids; 'nearest': each "
        "particle pairs an observation with its most likely landmark inside the χ² gate.")
    version: Literal[1, 2] = Field(
        1, description="1: sample the pose from the motion model (FastSLAM 1.0); 2: sample it "
        "from the Gaussian that also takes the step's observations in (FastSLAM 2.0, IJCAI 2003, "
        "Eq. 12-15).")
    particles: int = Field(
        100, ge=1, description="Number of particles (AAAI 2002, section 5: 100).")
    new_landmark_probability: float = Field(
        0.9999, gt=0, lt=1, description="Per particle, an observation outside this χ² gate of "
        "every landmark starts a new landmark (the 'p0' likelihood threshold of AAAI 2002, "
        "section 4, expressed as a gate); inside the association gate it updates the most "
        "likely landmark; between the two it is dropped.")
    resampling: Literal["systematic", "stratified", "multinomial", "residual"] = Field(
        "systematic", description="Resampling scheme (toolkit.resampling).")
    resample_threshold: float = Field(
        0.5, ge=0, le=1, description="Resample when N_eff < threshold x N (not in the papers; "
        "the common choice, as in gmapping).")
    remove_unreliable: bool = Field(
        True, description="Negative evidence (AAAI 2002, section 4): a landmark's counter gains "
        "1 per sighting and loses miss_penalty each step it is predicted in view but not seen; "
        "it is removed below 0. Not used with known ids.")
    miss_penalty: float = Field(
        0.5, ge=0, description="Counter lost per predicted-but-unseen step.")
    initial_quality: float = Field(
        2.0, ge=0, description="Counter of a new landmark (not in the papers).")
