"""Peak memory of the ``rbpf`` backend against particle count and log length (docs/rbpf.md).

Usage: python scripts/rbpf_memory.py [LOG]   (default intel)

Each point is one ``slamkit bench rbpf`` in its own process, so every peak RSS starts from a
fresh interpreter. Prints, per particle count and number of scans: peak RSS, RSS before the
run, the log-odds tiles the shared maps hold and the MiB of all their tiles (log-odds and mean
hits), and the same for N unshared maps.
"""

from __future__ import annotations

import json
import subprocess
import sys

PARTICLES = (10, 30, 100)
SCANS = (300, 600, None)


def bench(log: str, particles: int, scans: int | None) -> dict:
    cmd = [sys.executable, "-m", "toolkit.cli.app", "bench", "rbpf", "-p", f"log={log}",
           "-p", f"particles={particles}", "--format", "json"]
    if scans is not None:
        cmd += ["-p", f"scans={scans}"]
    out = subprocess.run(cmd, check=True, capture_output=True, text=True).stdout
    return json.loads(out[out.index("{"):])


def main(log: str) -> None:
    print("| particles | scans | peak RSS MiB | RSS before MiB | tiles held (MiB) | "
          "tiles unshared (MiB) | ms per scan |")
    print("|---:|---:|---:|---:|---:|---:|---:|")
    for particles in PARTICLES:
        for scans in SCANS:
            r = bench(log, particles, scans)
            print(f"| {particles} | {r['scans']} | {r['peak_rss_mb']:.0f} | "
                  f"{r['rss_before_mb']:.0f} | {r['distinct_tiles']} "
                  f"({r['held_tile_mib']:.0f}) | {r['referenced_tiles']} "
                  f"({r['unshared_tile_mib']:.0f}) | {r['ms_per_scan']:.1f} |", flush=True)


if __name__ == "__main__":
    main(sys.argv[1] if len(sys.argv) > 1 else "intel")
