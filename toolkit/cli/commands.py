"""Library functions behind the listing and evaluation subcommands."""

from __future__ import annotations

import inspect
from pathlib import Path
from typing import Any

from toolkit.backend import OnlineBackend
from toolkit.datasets import registered_datasets
from toolkit.config.experiment import DATASET_SOURCES


def backend_records() -> list[dict[str, Any]]:
    """One record per registered backend: name, needs, online/batch, first docstring line."""
    from toolkit.registry import available_backends

    records = []
    for name, cls in available_backends().items():
        doc = inspect.getdoc(cls) or ""
        records.append({
            "name": name,
            "needs": ", ".join(sorted(cls.needs)),
            "kind": "online" if issubclass(cls, OnlineBackend) else "batch",
            "description": doc.splitlines()[0] if doc else "",
            "params": list(cls.Config.model_fields),
        })
    return records


def dataset_records(data_path: Path) -> list[dict[str, Any]]:
    """One record per registered dataset and per simulator world, with availability."""
    from toolkit.datasets import is_available
    from toolkit.sim import list_worlds

    records = []
    for name, entry in registered_datasets().items():
        spec = DATASET_SOURCES[entry.spec["source"]].model_validate(entry.spec)
        records.append({"name": name, "source": spec.source,
                        "available": is_available(spec, data_path),
                        "description": entry.description, "citation": entry.citation})
    registered_worlds = {e.spec.get("world") for e in registered_datasets().values()}
    for world in list_worlds():
        if world not in registered_worlds:
            records.append({"name": world, "source": "simulated", "available": True,
                            "description": "simulator world", "citation": "slamkit"})
    return records


def evaluate_files(reference: Path, estimate: Path, align: str, rpe_delta: float, rpe_unit: str,
                   max_diff: float) -> dict[str, Any]:
    """ATE and RPE of two TUM trajectory files, associated by time stamp."""
    from evaluation.association import associate
    from evaluation.ate import ate
    from evaluation.rpe import rpe
    from toolkit.errors import ConfigError
    from toolkit.io import read_tum

    if align not in ("se2", "sim2", "none"):
        raise ConfigError(f"--align {align!r}: choose se2, sim2 or none")
    if rpe_unit not in ("frames", "m"):
        raise ConfigError(f"--rpe-unit {rpe_unit!r}: choose frames or m")
    ref, est = associate(read_tum(reference), read_tum(estimate), max_diff=max_diff)
    out: dict[str, Any] = {"reference": str(reference), "estimate": str(estimate),
                           "n_matched": len(ref)}
    out.update(ate(ref, est, align=align).as_dict())
    out.update(rpe(ref, est, delta=rpe_delta, unit=rpe_unit).as_dict())
    return out
