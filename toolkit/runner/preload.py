"""Imported once by the worker forkserver: load the toolkit and every registered backend.

Forked workers then start with backends (and numba caches) already imported.
"""

import toolkit.runner.execute  # noqa: F401
from toolkit.registry import load_entry_points

load_entry_points()
import toolkit.sim  # noqa: E402,F401  (numba and the simulator's kernels: same baseline for every run)
