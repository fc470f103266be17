"""The runner: expands an experiment into runs, executes them in worker processes, stores results.

Top layer: it may import :mod:`evaluation`; it reaches backends only through
:mod:`toolkit.registry`.
"""
