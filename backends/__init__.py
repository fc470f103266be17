"""Built-in SLAM backends. Importing this package registers them all.

The package is announced to :mod:`toolkit.registry` through the ``slamkit.backends`` entry
point in ``pyproject.toml``, the same way an external package adds its own backends.
"""

from backends import odometry  # noqa: F401  (registers "odometry")
from backends import duckett_ga  # noqa: F401
# backends.pso_ga (issue 4) is in progress: its building blocks and both searches work and are
# tested, but it is not yet measured on the shared logs and is far too slow there at the
# paper's 100 generations for the quickstart, so it is not registered here yet.
