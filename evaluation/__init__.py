"""Evaluation layer: trajectory error, map consistency, comparison tables.

Imports only the core (:mod:`toolkit` types); reads estimates, never backend internals.
"""
