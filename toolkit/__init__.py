"""slamkit core: types, log readers, simulator, kernels, config, backend interface and registry.

The core never imports :mod:`backends`, :mod:`evaluation`, :mod:`toolkit.runner` or
:mod:`toolkit.cli`; those sit on top of it (see ``docs/architecture.md``).
"""

__version__ = "0.1.0"
