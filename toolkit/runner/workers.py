"""Run each job in its own worker process, a bounded number at a time.

One process per run (from a ``forkserver`` that has the toolkit preloaded) so a backend that
crashes, leaks or is killed for memory takes only its own run down; the parent turns that
into a ``failed`` row and the sweep goes on.
"""

from __future__ import annotations

import multiprocessing as mp
import os
import resource
import threading
import time
from collections.abc import Callable, Iterator
from multiprocessing.connection import Connection, wait
from pathlib import Path
from typing import Any

from toolkit.runner.execute import blank_row, execute_run
from toolkit.runner.manifest import now_iso
from toolkit.runner.plan import RunSpec

_PRELOAD = ["toolkit.runner.preload"]


def _exit_when_orphaned(sweep_pid: int, interval_s: float = 1.0) -> None:
    """End this worker once the sweep process ``sweep_pid`` is gone.

    A sweep killed outright cannot stop its workers (nor does the forkserver they are forked
    from end with it); without this they would run on, taking the cores of the next sweep.
    """

    def watch() -> None:
        while True:
            time.sleep(interval_s)
            try:
                os.kill(sweep_pid, 0)
            except ProcessLookupError:
                os._exit(1)

    threading.Thread(target=watch, name="orphan-watch", daemon=True).start()


def _child(spec: RunSpec, data_path: Path, conn: Connection, sweep_pid: int) -> None:
    _exit_when_orphaned(sweep_pid)
    if spec.limits.memory_mb:
        limit = spec.limits.memory_mb * 1024 * 1024
        resource.setrlimit(resource.RLIMIT_AS, (limit, limit))
    conn.send(execute_run(spec, data_path))
    conn.close()


def _died_row(spec: RunSpec, reason: str) -> dict[str, Any]:
    row = blank_row(spec, started_at=now_iso())
    row.update(status="failed", error=reason, finished_at=now_iso())
    return row


def run_in_processes(
    specs: list[RunSpec], data_path: Path, workers: int, on_start: Callable[[RunSpec], None] = None
) -> Iterator[tuple[RunSpec, dict[str, Any]]]:
    """Yield ``(spec, row)`` as runs finish, running at most ``workers`` at once."""
    ctx = mp.get_context("forkserver")
    ctx.set_forkserver_preload(_PRELOAD)
    pending = list(reversed(specs))
    active: dict[Any, tuple[RunSpec, Any, Connection, float]] = {}
    while pending or active:
        while pending and len(active) < workers:
            spec = pending.pop()
            recv, send = ctx.Pipe(duplex=False)
            proc = ctx.Process(target=_child, args=(spec, data_path, send, os.getpid()),
                               daemon=True)
            proc.start()
            send.close()
            active[proc.sentinel] = (spec, proc, recv, time.monotonic())
            if on_start:
                on_start(spec)
        ready = wait(list(active) + [a[2] for a in active.values()], timeout=1.0)
        yield from _collect(active, ready)


def _collect(active: dict, ready: list) -> Iterator[tuple[RunSpec, dict[str, Any]]]:
    for sentinel, (spec, proc, recv, started) in list(active.items()):
        row = None
        if recv in ready or sentinel in ready:
            if recv.poll():
                try:
                    row = recv.recv()
                except EOFError:
                    row = None
            proc.join(timeout=5)
            if row is None and proc.exitcode is not None:
                row = _died_row(spec, _death_reason(proc.exitcode))
        timeout = spec.limits.timeout_s
        if row is None and timeout and time.monotonic() - started > timeout:
            proc.kill()
            proc.join()
            row = _died_row(spec, f"timed out after {timeout:g} s (limits.timeout_s)")
        if row is not None:
            recv.close()
            del active[sentinel]
            yield spec, row


def _death_reason(exitcode: int) -> str:
    if exitcode < 0:
        hint = " (killed, e.g. out of memory)" if exitcode == -9 else ""
        return f"worker process died from signal {-exitcode}{hint}"
    return f"worker process exited with code {exitcode} without a result"
