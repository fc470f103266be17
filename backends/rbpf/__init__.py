"""``rbpf``: gmapping-style Rao-Blackwellized particle filter with firefly particle
optimisation and its rivals (importing this registers the backend and ``bench rbpf``)."""

from backends.rbpf.backend import RbpfBackend
from backends.rbpf.config import RbpfConfig
from backends.rbpf import benchmark  # noqa: F401  (registers `bench rbpf`)

__all__ = ["RbpfBackend", "RbpfConfig", "benchmark"]
