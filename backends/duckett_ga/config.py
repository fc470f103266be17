"""Settings of the ``duckett-ga`` backend.

The defaults are the paper's (Duckett, "A genetic algorithm for simultaneous localization and
mapping", sections III–V); every switch that departs from it is off by default and says what
it changes.
"""

from __future__ import annotations

from typing import Literal

from pydantic import Field, model_validator

from toolkit.backend import BackendConfig


class DuckettGAConfig(BackendConfig):
    """Genetic-algorithm SLAM over per-segment odometry correction factors."""

    # Chromosome encoding (section III (iii), section IV.A).
    segment_length: float = Field(
        3.0, gt=0,
        description="Odometry travel per segment, m (IV.A: 'segments of 3 meters in length').",
    )
    distance_bound: float = Field(
        0.02, gt=0, lt=1,
        description="d_max: distance correction factors lie in [-d_max, +d_max] (IV.A: ±2 %).",
    )
    rotation_bound: float = Field(
        0.02, gt=0, lt=1,
        description="a_max: rotation correction factors lie in [-a_max, +a_max] (IV.A: ±2 %); "
        "used when rotation_mode is 'multiplicative'.",
    )
    rotation_mode: Literal["multiplicative", "additive"] = Field(
        "multiplicative",
        description="'multiplicative' (paper, IV.A): alpha'_j = alpha_j (1 + da_k). "
        "'additive' (variant): alpha'_j = alpha_j + da_k delta_j, da_k a heading drift in "
        "rad per metre, which can also correct the heading on straight segments.",
    )
    additive_rotation_bound: float = Field(
        0.02, gt=0, le=1,
        description="Bound on da_k in 'additive' mode, rad/m: 0.06 rad (3.4 deg) per 3 m "
        "segment. Fitting the corrections to freiburg-101's reference, the per-segment heading "
        "drift needed is 0.017 rad/m (median) to 0.033 rad/m (90th percentile), and at 0.02 the "
        "best reachable ATE is already 5 cm (at ±2 % multiplicative: 8.3 m); the simulator's "
        "default errors amount to about 0.002 rad/m.",
    )
    # Fitness (section IV.B).
    resolution: float = Field(0.1, gt=0, description="Grid cell size, m (IV.B: 10 cm).")
    beam_step: int = Field(5, ge=1, description="Use 1 of every beam_step beams (IV.B: 1 of 5).")
    range_cut: float = Field(8.0, gt=0, description="Readings beyond this are cut, m.")
    weight: float = Field(0.3, ge=0, description="w in F = MC1 + w MC2 (IV.B: 0.3).")
    compactness: Literal["bbox", "occupied_cells"] = Field(
        "bbox",
        description="'bbox' (paper, IV.B): MC2 is the area of the occupied bounding box in "
        "cells. 'occupied_cells' (variant): MC2 is replaced by the number of occupied cells, "
        "which does not depend on the map's orientation in the grid.",
    )
    # Search (sections IV.C and V).
    population_size: int = Field(50, ge=2, description="Strings per generation (V: 50).")
    generations: int = Field(
        150, ge=1,
        description="Populations evaluated, the initial one included (V: 150, i.e. 7500 maps).",
    )
    lambda_max: float = Field(
        1.5, ge=1, le=2, description="Expected offspring of the fittest string (IV.C: 1.5)."
    )
    lambda_min: float = Field(
        0.5, ge=0, le=1, description="Expected offspring of the weakest string (IV.C: 0.5)."
    )
    crossover_probability: float = Field(
        0.85, ge=0, le=1, description="Probability that a pair is crossed (IV.C: 0.85)."
    )
    mutation_probability: float = Field(
        0.005, ge=0, le=1, description="Per-gene probability of mutation (IV.C: 0.005)."
    )
    # Variants (all off by default).
    elitism: int = Field(
        0, ge=0,
        description="Copy the best k strings unchanged into the next generation, replacing k "
        "offspring (variant; the paper has none).",
    )
    init: Literal["uniform", "odometry"] = Field(
        "uniform",
        description="'uniform' (paper, IV.A): genes uniform in their range. 'odometry' "
        "(variant): one zero-correction string (the dead reckoning) plus strings drawn from "
        "a Gaussian of std init_sigma times the bound, clipped to the range.",
    )
    init_sigma: float = Field(
        0.25, gt=0, le=1, description="Std of the 'odometry' initialisation, in units of the bound."
    )
    local_refinement: bool = Field(
        False,
        description="After the GA, coordinate descent on the best string (the local search "
        "the paper proposes as future work, VI).",
    )
    refinement_evaluations: int = Field(
        1000, ge=2, description="Fitness evaluations the local refinement may spend."
    )
    refinement_step: float = Field(
        0.25, gt=0, le=1,
        description="First step of the refinement, in units of each gene's bound; halved "
        "after a sweep over all genes without improvement.",
    )

    @model_validator(mode="after")
    def _check(self) -> "DuckettGAConfig":
        if abs(self.lambda_max + self.lambda_min - 2.0) > 1e-9:
            raise ValueError(
                "lambda_max + lambda_min must be 2 so that expected offspring sum to the "
                f"population size (got {self.lambda_max} + {self.lambda_min})"
            )
        if self.elitism >= self.population_size:
            raise ValueError(f"elitism ({self.elitism}) must be below population_size")
        return self

    @property
    def rotation_limit(self) -> float:
        """The bound of the rotation genes in the selected ``rotation_mode``."""
        if self.rotation_mode == "additive":
            return self.additive_rotation_bound
        return self.rotation_bound
