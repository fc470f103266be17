"""``duckett-ga``: Duckett's genetic algorithm for SLAM (importing this registers it).

Duckett, "A genetic algorithm for simultaneous localization and mapping": search
the space of robot trajectories, coded as per-segment odometry correction factors, for the
one whose occupancy grid is most consistent and compact.
"""

from backends.duckett_ga.backend import DuckettGABackend, grid_fitness
from backends.duckett_ga.config import DuckettGAConfig

__all__ = ["DuckettGABackend", "DuckettGAConfig", "grid_fitness"]
