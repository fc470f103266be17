"""Wall time of the ``rbpf`` backend's stages on a shared CARMEN log (docs/rbpf.md, "Speed").

Usage::

    python scripts/rbpf_stages.py fhw --params '{"optimiser": "gradient-descent"}'
    python scripts/rbpf_stages.py edmonton --params '{"optimiser": "none", "max_range": 50}'

Wraps the filter's stage methods (the proposal, its hill climbing, every batch of likelihood
evaluations, the optimiser, the map update, resampling, the overlap measure) with timers,
runs the filter once on 5 scans to compile the kernels, then once on the log (or its first
``--scans`` steps) with seed 0, and prints each stage's total seconds, calls and ms per call.
Stages nest (the hill climbing is inside the proposal), so the column does not add up to the
wall time. The timers add a few microseconds per call.
"""

from __future__ import annotations

import argparse
import collections
import json
import time

import numpy as np

from backends.rbpf import RbpfBackend, RbpfConfig
from backends.rbpf import filter as rbpf_filter
from backends.rbpf import likelihood, maps
from backends.rbpf.benchmark import load_log

#: (class, method, label) of the timed stages.
STAGES = (
    (rbpf_filter.ParticleFilter, "update", "step"),
    (rbpf_filter.ParticleFilter, "improved_proposal", "proposal"),
    (likelihood.ScanModel, "hill_climb", "hill climbing"),
    (likelihood.ScanModel, "_evaluate", "likelihood batches"),
    (rbpf_filter.ParticleFilter, "optimise", "optimiser"),
    (maps.TileMaps, "integrate", "map update"),
    (maps.TileMaps, "resample", "resampling"),
    (likelihood.ScanModel, "overlap", "overlap measure"),
)


def instrument(seconds: dict[str, float], calls: collections.Counter) -> None:
    """Replace every stage method by a timed wrapper that adds to ``seconds`` and ``calls``."""
    for cls, name, label in STAGES:
        method = getattr(cls, name)

        def timed(*args, _method=method, _label=label, **kwargs):
            started = time.perf_counter()
            try:
                return _method(*args, **kwargs)
            finally:
                seconds[_label] += time.perf_counter() - started
                calls[_label] += 1

        setattr(cls, name, timed)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("log", help="shared CARMEN log name, e.g. fhw")
    parser.add_argument("--params", default="{}", help="JSON object of RbpfConfig fields")
    parser.add_argument("--particles", type=int, default=30)
    parser.add_argument("--scans", type=int, default=None, help="only the first steps")
    args = parser.parse_args()
    config = RbpfConfig(**{"particles": args.particles, **json.loads(args.params)})
    log = load_log(args.log)
    if args.scans is not None:
        log = log.head(args.scans)
    seconds: dict[str, float] = collections.defaultdict(float)
    calls: collections.Counter = collections.Counter()
    instrument(seconds, calls)
    RbpfBackend(config).run(log.head(min(5, len(log))), np.random.default_rng(0))
    seconds.clear()
    calls.clear()
    started = time.perf_counter()
    RbpfBackend(config).run(log, np.random.default_rng(0))
    wall = time.perf_counter() - started
    print(f"{args.log}, {len(log)} steps, {args.particles} particles, {args.params}: "
          f"wall {wall:.1f} s")
    for label, total in sorted(seconds.items(), key=lambda item: -item[1]):
        print(f"  {label:20s} {total:7.2f} s  {calls[label]:6d} calls  "
              f"{1000 * total / calls[label]:7.2f} ms per call")


if __name__ == "__main__":
    main()
