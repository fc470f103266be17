"""The ``rbpf`` backend and a C++ gmapping binary on the same shared logs, in one run.

Usage::

    python scripts/rbpf_vs_gmapping.py GMAPPING_BINARY \\
        --runs 'intel:none,aces:gradient-descent,edmonton:none:50' --seeds 1,2,3

For every ``log:optimiser[:max_range]`` and seed: the filter (30 particles by default, after
a 5-step warm-up that compiles its kernels) and then the binary
(``backends.rbpf.gmapping_reference``'s protocol, same particle count and seed) on the same
log, back to back, so that both wall times come from the same stretch of this machine's
drifting speed (docs/rbpf.md, "Against gmapping in the same run"). Prints one markdown row
per run: both ATE RMSEs (``evaluation.ate``, SE(2) alignment), both wall times, their ratio
and gmapping's peak RSS.
"""

from __future__ import annotations

import argparse
import time

import numpy as np

from backends.rbpf import RbpfBackend, RbpfConfig
from backends.rbpf.benchmark import load_log
from backends.rbpf.gmapping_reference import run_gmapping
from evaluation.ate import ate


def parse_runs(text: str) -> list[tuple[str, str, float | None]]:
    """``log:optimiser[:max_range]`` items, comma-separated."""
    runs = []
    for item in text.split(","):
        parts = item.split(":")
        if len(parts) not in (2, 3):
            raise SystemExit(f"--runs item {item!r}: want log:optimiser[:max_range]")
        runs.append((parts[0], parts[1], float(parts[2]) if len(parts) == 3 else None))
    return runs


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("gmapping", help="path of the gmapping binary")
    parser.add_argument("--runs", required=True, help="log:optimiser[:max_range],...")
    parser.add_argument("--seeds", default="1,2,3")
    parser.add_argument("--particles", type=int, default=30)
    args = parser.parse_args()
    seeds = [int(s) for s in args.seeds.split(",")]
    print("| log | optimiser, range | seed | rbpf ATE, m | gmapping ATE, m | rbpf wall, s "
          "| gmapping wall, s | ratio | gmapping peak, MiB |")
    print("|---|---|---:|---:|---:|---:|---:|---:|---:|")
    for name, optimiser, max_range in parse_runs(args.runs):
        log = load_log(name)
        ranged = {} if max_range is None else {"max_range": max_range}
        config = RbpfConfig(particles=args.particles, optimiser=optimiser, **ranged)
        RbpfBackend(config).run(log.head(5), np.random.default_rng(0))  # compile
        for seed in seeds:
            started = time.perf_counter()
            ours = RbpfBackend(config).run(log, np.random.default_rng(seed)).trajectory
            wall = time.perf_counter() - started
            report, theirs = run_gmapping(args.gmapping, log, args.particles, seed)
            print(f"| {name} | {optimiser}, {config.max_range:g} m | {seed} "
                  f"| {ate(log.reference, ours).rmse:.3f} | {ate(log.reference, theirs).rmse:.3f} "
                  f"| {wall:.1f} | {report['wall_s']:.1f} | {wall / report['wall_s']:.2f} "
                  f"| {report['peak_rss_mib']:.0f} |", flush=True)


if __name__ == "__main__":
    main()
