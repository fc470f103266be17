"""Settings of the ``kiss-icp`` backend.

The fields mirror kiss-icp's own ``KISSConfig`` (``kiss_icp/config/config.py``, version 1.3):
``data``, ``mapping``, ``registration`` and ``adaptive_threshold``, flattened into one model.
Two defaults depart from kiss-icp's, and each field says so and why: ``max_range`` and
``voxel_size`` are set for these indoor 2D logs (kiss-icp ships 100 m and the rule
``voxel_size = max_range / 100``, that is 1 m), and ``max_num_threads`` is 1 so that a run
is repeatable bit for bit. :meth:`KissICPConfig.kiss_icp_defaults` gives kiss-icp's own
settings. ``deskew`` is always off: a CARMEN scan has no per-beam time stamps.

Vizzo et al., "KISS-ICP: In Defense of Point-to-Point ICP -- Simple, Accurate, and Robust
Registration If Done the Right Way", IEEE RA-L 8(2), 2023.
"""

from __future__ import annotations

from typing import Any, Literal

from pydantic import Field, model_validator

from toolkit.backend import BackendConfig

#: kiss-icp's own ``DataConfig.max_range``, metres.
KISS_ICP_MAX_RANGE = 100.0


class KissICPConfig(BackendConfig):
    """KISS-ICP odometry on planar scans lifted to 3D at z = 0."""

    initial_guess: Literal["odometry", "constant_velocity"] = Field(
        "odometry",
        description="Prediction that ICP starts from. 'constant_velocity' (kiss-icp's own, "
        "Vizzo et al. Sec. III-B): the last relative motion repeated. 'odometry': the log's "
        "wheel-odometry increment. On the shared logs the constant-velocity prediction loses "
        "track (ATE 12-26 m), the odometry guess beats dead reckoning (backend.py).",
    )
    max_range: float = Field(
        20.0, gt=0,
        description="Points farther than this from the sensor are dropped, and map points "
        "farther than this from the robot are removed, m; also scales the rotation part of "
        "the adaptive threshold (Sec. III-C). kiss-icp's default is 100 m; 20 m keeps 95 % "
        "or more of the hits in these indoor logs. With 20 m and 0.3 m voxels the odometry-"
        "guess ATE is lower than with kiss-icp's 100 m / 1 m on five of the six shared logs "
        "(intel 7.2 vs 13.2, aces 0.78 vs 5.9, freiburg-079 4.1 vs 6.4, fhw 2.4 vs 6.9, "
        "freiburg-101 0.12 vs 0.89 m; edmonton 0.38 vs 0.30 m), and on the simulated "
        "office loop (0.24 vs 1.8 m).",
    )
    min_range: float = Field(
        0.0, ge=0, description="Points at or closer than this are dropped, m (kiss-icp: 0)."
    )
    voxel_size: float | None = Field(
        0.3, gt=0,
        description="Map voxel edge, m. The map keeps points 0.5 voxel apart and ICP uses "
        "the frame downsampled to 1.5 voxel (Sec. III-A); correspondences are searched in the "
        "27 voxels around a point. None applies kiss-icp's rule max_range / 100 "
        "(kiss_icp.config.load_config); 0.3 m is this backend's indoor default.",
    )
    max_points_per_voxel: int = Field(
        20, ge=1, description="Points kept per map voxel (kiss-icp: 20)."
    )
    initial_threshold: float = Field(
        2.0, gt=0,
        description="Adaptive threshold sigma before any motion has been seen, m (kiss-icp: "
        "2.0); ICP takes correspondences within 3 sigma and uses sigma as its kernel scale.",
    )
    min_motion_th: float = Field(
        0.1, ge=0,
        description="A prediction error (model deviation) below this does not update the "
        "adaptive threshold, m (kiss-icp: 0.1).",
    )
    fixed_threshold: float | None = Field(
        None, gt=0,
        description="A constant sigma instead of the adaptive one, m (kiss-icp: None).",
    )
    max_num_iterations: int = Field(
        500, ge=1, description="ICP iterations per scan at most (kiss-icp: 500)."
    )
    convergence_criterion: float = Field(
        1e-4, gt=0,
        description="ICP stops when the norm of the update (se(3) vector) is below this "
        "(kiss-icp: 1e-4).",
    )
    max_num_threads: int = Field(
        1, ge=0,
        description="TBB threads, 0 = all cores (kiss-icp: 0). 1 by default: kiss-icp sums "
        "its normal equations with tbb::parallel_reduce, whose order, and so the last bits "
        "of every pose, varies from run to run with more threads. kiss-icp sets this once "
        "per process (a static tbb::global_control): the first kiss-icp registration built "
        "in a process fixes it for all later ones.",
    )

    @model_validator(mode="after")
    def _ranges_ordered(self) -> "KissICPConfig":
        if self.min_range >= self.max_range:
            # kiss-icp's load_config prints a warning and sets min_range to 0; say it instead.
            raise ValueError(f"min_range {self.min_range} must be below max_range {self.max_range}")
        return self

    @property
    def resolved_voxel_size(self) -> float:
        """The voxel edge in force, m: ``voxel_size``, or kiss-icp's ``max_range / 100``."""
        return self.voxel_size if self.voxel_size is not None else self.max_range / 100.0

    @classmethod
    def kiss_icp_defaults(cls, **overrides: Any) -> "KissICPConfig":
        """kiss-icp's shipped settings (max range 100 m, voxel 1 m by its rule), deskew off.

        ``max_num_threads`` stays 1 (repeatable) unless overridden.
        """
        values: dict[str, Any] = {"max_range": KISS_ICP_MAX_RANGE, "voxel_size": None}
        values.update(overrides)
        return cls(**values)
