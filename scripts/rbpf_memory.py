"""Peak memory of the ``rbpf`` backend against particle count and log length (docs/rbpf.md).

Usage: python scripts/rbpf_memory.py [LOG]   (default intel)

Each point is one ``slamkit bench rbpf`` in its own process, so every peak RSS starts from a
fresh interpreter. Prints, per particle count and number of scans: peak RSS, RSS before the
run, the tiles the shared maps hold, and the tiles N unshared maps would hold (32 x 32 cells of
a float32 log-odds and, with the default ``hit_means``, 6 bytes of mean hit and count: 10 KiB).
"""

from __future__ import annotations

import json
import subprocess
import sys

from backends.rbpf import RbpfConfig

PARTICLES = (10, 30, 100)
SCANS = (300, 600, None)
_DEFAULTS = RbpfConfig()
TILE_KIB = _DEFAULTS.tile_size ** 2 * (4 + 6 * _DEFAULTS.hit_means) / 1024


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
            held, unshared = r["distinct_tiles"], r["referenced_tiles"]
            print(f"| {particles} | {r['scans']} | {r['peak_rss_mb']:.0f} | "
                  f"{r['rss_before_mb']:.0f} | {held} ({held * TILE_KIB / 1024:.0f}) | "
                  f"{unshared} ({unshared * TILE_KIB / 1024:.0f}) | {r['ms_per_scan']:.1f} |",
                  flush=True)


if __name__ == "__main__":
    main(sys.argv[1] if len(sys.argv) > 1 else "intel")
