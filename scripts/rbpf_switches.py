"""ATE of the ``rbpf`` backend with some config fields changed, per log and seed (docs/rbpf.md).

Usage::

    python scripts/rbpf_switches.py '{"match_score": "gmapping"}' --logs intel,aces --seeds 0,1,2
    python scripts/rbpf_switches.py '{"hit_means": false}' --logs office-loop --particles 20

The first argument is a JSON object of ``RbpfConfig`` fields (``{}``: the defaults). A log is
a shared CARMEN log name or ``office-loop`` (the simulated world of ``slamkit validate``, world
seed 1). Each run is one ``RbpfBackend.run`` in this process, scored with ``evaluation.ate``
(SE(2) alignment); one line per run: log, seed, ATE RMSE (m), wall time (s).
"""

from __future__ import annotations

import argparse
import json
import time

import numpy as np

from backends.rbpf import RbpfBackend, RbpfConfig
from backends.rbpf.benchmark import load_log
from evaluation.ate import ate
from toolkit.sim import simulate


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("params", help="JSON object of RbpfConfig fields")
    parser.add_argument("--logs", default="intel", help="comma-separated log names")
    parser.add_argument("--seeds", default="0,1,2", help="comma-separated run seeds")
    parser.add_argument("--particles", type=int, default=30)
    args = parser.parse_args()
    params = json.loads(args.params)
    config = RbpfConfig(**{"particles": args.particles, **params})
    for name in args.logs.split(","):
        log = simulate("office-loop", seed=1) if name == "office-loop" else load_log(name)
        for seed in (int(s) for s in args.seeds.split(",")):
            started = time.perf_counter()
            estimate = RbpfBackend(config).run(log, np.random.default_rng(seed))
            error = ate(log.reference, estimate.trajectory).rmse
            print(f"{json.dumps(params)} {config.particles} {name} seed {seed}: "
                  f"ATE {error:.3f} m, {time.perf_counter() - started:.0f} s", flush=True)


if __name__ == "__main__":
    main()
