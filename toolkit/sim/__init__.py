"""2D world simulator: laser, odometry and landmark logs with exact ground truth.

* :func:`simulate` — one :class:`~toolkit.types.Log` for a ``(world, seed)`` pair.
* :class:`SimulationConfig` — robot, controller, odometry-error and sensor parameters.
* :func:`list_worlds`, :func:`get_world` — the built-in worlds and their geometry.
"""

from toolkit.sim.config import SimulationConfig
from toolkit.sim.simulate import simulate
from toolkit.sim.worlds import World, get_world, list_worlds

__all__ = ["SimulationConfig", "World", "get_world", "list_worlds", "simulate"]
