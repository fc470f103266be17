"""The experiment file: which datasets, which backends with which parameters, which seeds.

Example (``data/experiments/quickstart.yaml``)::

    name: quickstart
    output: results/quickstart
    seeds: [0, 1, 2]
    datasets:
      - {name: intel, source: carmen, path: carmen/intel-corrected.log.gz}
      - {name: office-loop, source: simulated, world: office-loop, seed: 1}
      - freiburg-079                      # a name from data/datasets.yaml
    backends:
      - {name: odometry}

Parsing lives in :mod:`toolkit.config.loading`; these are the validated shapes.
"""

from __future__ import annotations

from typing import Annotated, Any, Literal, Union

from pydantic import BaseModel, ConfigDict, Field


class _Strict(BaseModel):
    model_config = ConfigDict(extra="forbid", frozen=True)


class CarmenDataset(_Strict):
    """A CARMEN log (``.log``, ``.clf``, optionally gzip) under the data path."""

    source: Literal["carmen"] = "carmen"
    name: str = Field(description="Name shown in tables.")
    path: str = Field(description="File, relative to the data path (or absolute).")
    sha256: str | None = Field(None, description="Expected checksum; checked when given.")
    when_available: bool = Field(
        False,
        description="Skip (with a notice) when the file is missing, except under CI=true.",
    )


class SimulatedDataset(_Strict):
    """A world from the built-in simulator; its ``seed`` fixes world, path and sensor noise."""

    source: Literal["simulated"] = "simulated"
    name: str = Field(description="Name shown in tables.")
    world: str = Field(description="Simulator world, see `slamkit datasets`.")
    seed: int = Field(0, ge=0, description="Seed of the simulated data (not of the backends).")
    params: dict[str, Any] = Field(
        default_factory=dict, description="Overrides of toolkit.sim.SimulationConfig fields."
    )


class GtsamDataset(_Strict):
    """A data file shipped in the gtsam wheel (``gtsam/Data``), e.g. ``victoria_park.txt``."""

    source: Literal["gtsam"] = "gtsam"
    name: str = Field(description="Name shown in tables.")
    file: str = Field(description="File name inside gtsam/Data.")
    reference: Literal["none", "smoothed"] = Field(
        "none",
        description="Reference trajectory to attach: none, or 'smoothed', the batch gtsam "
        "solution of odometry and landmark sightings (toolkit.landmarks.smoother); only for "
        "landmark logs (victoria_park.txt), not pose graphs.",
    )


DatasetSpec = Annotated[
    Union[CarmenDataset, SimulatedDataset, GtsamDataset], Field(discriminator="source")
]

#: Source name -> spec model, for validating one dataset entry at a time.
DATASET_SOURCES: dict[str, type[_Strict]] = {
    "carmen": CarmenDataset,
    "simulated": SimulatedDataset,
    "gtsam": GtsamDataset,
}


def dataset_spec(mapping: dict[str, Any]) -> CarmenDataset | SimulatedDataset | GtsamDataset:
    """Validate one resolved dataset mapping (a registered ``spec``, or a run's ``dataset``)
    into the model its ``source`` names."""
    return DATASET_SOURCES[mapping["source"]].model_validate(mapping)


class BackendSpec(_Strict):
    """One backend with its (already validated and resolved) parameters."""

    name: str = Field(description="Registered backend name, see `slamkit backends`.")
    label: str | None = Field(None, description="Name in tables; defaults to `name`.")
    params: dict[str, Any] = Field(default_factory=dict, description="The backend's config.")

    @property
    def display_name(self) -> str:
        return self.label or self.name


class AteMetric(_Strict):
    """Absolute trajectory error settings."""

    align: Literal["se2", "sim2", "none"] = Field(
        "se2", description="Least-squares alignment before ATE: rigid, with scale, or none."
    )


class RpeMetric(_Strict):
    """Relative pose error settings."""

    delta: float = Field(1.0, gt=0, description="Pair spacing, in `unit`.")
    unit: Literal["frames", "m"] = Field("m", description="Spacing in log steps or metres.")
    pairs_from: Literal["reference", "estimate"] = Field(
        "reference",
        description="Whose path picks metre-spaced pairs; the reference scores every backend "
        "on the same pairs.",
    )


class MapMetric(_Strict):
    """Map metrics: the map is rebuilt from the estimated trajectory and the log's scans."""

    resolution: float = Field(0.1, gt=0, description="Grid cell size, m (Duckett: 10 cm).")
    beam_step: int = Field(5, ge=1, description="Use every n-th beam (Duckett: 1 of 5).")
    range_cut: float = Field(8.0, gt=0, description="Beams are cut at this range, m.")
    weight: float = Field(0.3, ge=0, description="w in Duckett's F = MC1 + w·MC2.")


class LandmarkMetric(_Strict):
    """Landmark map metrics (backends that return landmarks)."""

    match_radius: float = Field(
        1.0, gt=0, description="An estimated landmark counts as a reference landmark's only "
        "within this distance after alignment, m.")


class MetricsConfig(_Strict):
    """Which metrics to compute; a metric set to null is skipped."""

    ate: AteMetric | None = Field(default_factory=AteMetric, description="ATE settings.")
    rpe: RpeMetric | None = Field(default_factory=RpeMetric, description="RPE settings.")
    map: MapMetric | None = Field(
        default_factory=MapMetric, description="Map consistency and agreement (logs with scans)."
    )
    landmarks: LandmarkMetric | None = Field(
        default_factory=LandmarkMetric, description="Landmark count and, where the log knows "
        "its landmarks (simulator, Victoria Park's smoothed map), their position error.")


class Limits(_Strict):
    """Per-run resource limits, enforced in the worker process."""

    timeout_s: float | None = Field(None, gt=0, description="Kill a run after this wall time.")
    memory_mb: int | None = Field(None, gt=0, description="Address-space limit per run.")


class Experiment(_Strict):
    """A whole experiment file, validated."""

    name: str = Field(description="Experiment name; part of every result row's key.")
    output: str = Field("", description="Results folder (default results/<name>).")
    seeds: list[int] = Field(default_factory=lambda: [0], min_length=1, description="Seeds.")
    datasets: list[DatasetSpec] = Field(min_length=1, description="Datasets to run on.")
    backends: list[BackendSpec] = Field(min_length=1, description="Backends to run.")
    backend_defaults: dict[str, dict[str, Any]] = Field(
        default_factory=dict, description="Per backend name, parameters every entry of that "
        "backend gets under its own (also with `backends: all`).")
    metrics: MetricsConfig = Field(default_factory=MetricsConfig, description="Metrics.")
    workers: int | None = Field(
        None, ge=0, description="Worker processes (default: cores; 0 = run in this process)."
    )
    limits: Limits = Field(default_factory=Limits, description="Per-run limits.")

    @property
    def output_dir(self) -> str:
        return self.output or f"results/{self.name}"
