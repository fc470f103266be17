"""On every shared log: the reference trajectory's map is more consistent than the raw
odometry's (MC1 lower), as the issue requires; 1 of 5 beams, 8 m cut, 10 cm cells.

Only MC1: F is not always lower (on edmonton the drifting odometry folds the map into a
smaller bounding box, so its MC2 term wins).
"""

import numpy as np
import pytest

from toolkit.grid import duckett_fitness, prepare_beams
from toolkit.io import read_carmen

LOGS = ["intel", "aces", "freiburg-079", "fhw", "freiburg-101", "edmonton"]


@pytest.mark.parametrize("name", LOGS)
def test_reference_map_beats_dead_reckoning(shared_data, name):
    log = read_carmen(shared_data / "carmen" / f"{name}-corrected.log.gz")
    beams = prepare_beams(log.scans, beam_step=5, range_cut=8.0)
    poses = np.stack([log.reference.poses, log.dead_reckoning().poses])
    result = duckett_fitness(poses, beams, resolution=0.1, weight=0.3)
    reference, odometry = result.mc1
    assert reference < odometry, f"{name}: MC1 reference {reference} >= odometry {odometry}"
