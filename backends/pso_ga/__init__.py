"""``pso-ga``: Omranpour & Shiry, "Reduced Search Space Algorithm for SLAM" (importing this
registers it).

PSO local search of every step's odometry error (section 3.1) and a GA global search over
Gaussian-spread part errors when a loop is detected (section 3.2).
"""

from backends.pso_ga.backend import PsoGaBackend
from backends.pso_ga.config import PsoGaConfig
from backends.pso_ga import benchmark  # noqa: F401  (registers `bench pso-ga`)

__all__ = ["PsoGaBackend", "PsoGaConfig"]
