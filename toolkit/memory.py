"""Peak resident memory of the current process, resettable on Linux.

``reset_peak()`` before a backend runs and ``peak_rss_mb()`` after give the process's peak RSS
while the backend ran (interpreter, libraries and the loaded log included), not the peak of
whatever came before it, such as a reader or a JIT compiler.
"""

from __future__ import annotations

import resource


def reset_peak() -> bool:
    """Reset the kernel's peak-RSS mark (``VmHWM``); False where the OS does not allow it."""
    try:
        with open("/proc/self/clear_refs", "w") as fh:
            fh.write("5")
        return True
    except OSError:
        return False


def _status_mb(field: str) -> float | None:
    try:
        with open("/proc/self/status") as fh:
            for line in fh:
                if line.startswith(field + ":"):
                    return int(line.split()[1]) / 1024.0  # kB
    except OSError:
        pass
    return None


def rss_mb() -> float | None:
    """Current resident set size, MiB (None where /proc is missing)."""
    return _status_mb("VmRSS")


def peak_rss_mb() -> float:
    """Peak resident set size since the last :func:`reset_peak` (else since start), MiB."""
    peak = _status_mb("VmHWM")
    if peak is not None:
        return peak
    return resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024.0  # Linux: KiB
