"""The common log model's own operations."""

import numpy as np

from toolkit.sim import SimulationConfig, simulate


def test_head_keeps_the_first_steps_of_everything():
    log = simulate("office-loop", seed=0, config=SimulationConfig())
    head = log.head(50)
    assert len(head) == 50 and len(head.odometry) == 49 and len(head.scans) == 50
    np.testing.assert_array_equal(head.scans.ranges, log.scans.ranges[:50])
    np.testing.assert_array_equal(head.reference.poses, log.reference.poses[:50])
    np.testing.assert_array_equal(head.dead_reckoning().poses, log.dead_reckoning().poses[:50])
    assert head.landmarks.step.max() < 50
    assert len(head.landmarks) == np.count_nonzero(log.landmarks.step < 50) > 0
    head.scans.ranges[0, 0] = -1.0  # no shared arrays
    assert log.scans.ranges[0, 0] != -1.0
    assert len(log.head(10**6)) == len(log) and len(log.head(0)) == 1
