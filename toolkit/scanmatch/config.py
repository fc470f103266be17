"""Settings of the shared scan matcher: :class:`ScanMatchConfig`."""

from __future__ import annotations

from typing import Literal

from pydantic import BaseModel, ConfigDict, Field


class ScanMatchConfig(BaseModel):
    """Correlative search (Olson 2009) followed by an optional ICP refinement.

    The defaults suit a SICK-like laser (0.5-1 degree beams) matched between consecutive
    scans with wheel odometry as the guess.
    """

    model_config = ConfigDict(extra="forbid")

    resolution: float = Field(
        0.05, gt=0, le=1, description="Cell side of the fine likelihood grid, m.")
    coarse_factor: int = Field(
        3, ge=1, le=64,
        description="Coarse cell side in fine cells: the coarse grid bounds the fine scores of "
                    "every translation within coarse_factor fine cells (Olson's multi-resolution "
                    "search); 3 is fastest for the default window (2.3x faster than 6 on intel), "
                    "wider windows want more, unitless.")
    sigma: float = Field(
        0.05, gt=0, le=2, description="Standard deviation of the likelihood field's Gaussian, m.")
    window_xy: float = Field(
        0.3, ge=0, le=20, description="Search half-width in x and in y around the guess, m.")
    window_theta: float = Field(
        0.25, ge=0, le=3.1416, description="Search half-width in theta around the guess, rad.")
    theta_step: float | None = Field(
        None, gt=0, le=1,
        description="Angular search step, rad; None: resolution / (longest query range), so that "
                    "the farthest point moves about one fine cell per step (Olson).")
    max_range: float = Field(
        15.0, gt=0, description="Query hits farther than this from the robot are ignored, m.")
    icp: Literal["point_to_line", "point_to_point", "open3d", "none"] = Field(
        "point_to_line",
        description="Refinement after the correlative search: Gauss-Newton point-to-line ICP, "
                    "closed-form point-to-point ICP, open3d point-to-plane ICP on the points "
                    "lifted to z = 0, or none.")
    icp_iterations: int = Field(30, ge=1, le=1000, description="Most ICP iterations.")
    icp_max_distance: float = Field(
        0.3, gt=0, le=10, description="ICP correspondence gate: farther pairs are ignored, m.")
    min_points: int = Field(
        20, ge=3,
        description="Fewer valid hits (query or reference) than this give ok=False, unitless.")
