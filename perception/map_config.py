"""Configuration of the multi-layer 2.5D maps (paper §3.1): grid, resolutions, and the constants the
paper leaves open. Every choice is explained next to its field; every value is validated.

The map frame ("ego level" frame) is the ego footprint — the ground point below the vehicle centre —
with x along the heading projected onto the horizontal, y to the left, z up against gravity (REP-103).
Roll and pitch are taken out so that a map value is an elevation, not a height in a tilted frame.
"""

from __future__ import annotations

import pydantic
from pydantic import Field

from foundation.config import StrictModel


class GridConfig(StrictModel):
    """Extent and cells. The paper gives neither; we take 64 m × 64 m at 0.5 m (128 × 128 cells), reaching
    54 m ahead — the distance covered in the 6 s horizon at 30 km/h (50 m) plus a margin — and 10 m behind."""

    x_min_m: float = Field(-10.0, ge=-200.0, le=0.0)
    x_max_m: float = Field(54.0, gt=0.0, le=200.0)
    y_min_m: float = Field(-32.0, ge=-200.0, le=0.0)
    y_max_m: float = Field(32.0, gt=0.0, le=200.0)
    cell_m: float = Field(0.5, ge=0.05, le=5.0, description="finest resolution")
    level_factors: tuple[int, ...] = Field(
        (1, 2, 4), min_length=1, max_length=6,
        description="cell size of each resolution in fine cells, finest first (paper: three resolutions)",
    )

    @pydantic.model_validator(mode="after")
    def _consistent(self) -> "GridConfig":
        f = self.level_factors
        if f[0] != 1 or any(b <= a or b % a for a, b in zip(f, f[1:])):
            raise ValueError(f"level_factors {f} must start at 1 and each must be a larger multiple of the one before")
        for name, lo, hi in (("x", self.x_min_m, self.x_max_m), ("y", self.y_min_m, self.y_max_m)):
            cells = (hi - lo) / self.cell_m
            if abs(cells - round(cells)) > 1e-9 or round(cells) % f[-1]:
                raise ValueError(f"{name} extent {hi - lo} m must be a whole number of coarsest cells "
                                 f"({f[-1]} × {self.cell_m} m)")
        return self


class StatisticsConfig(StrictModel):
    min_points_per_cell: int = Field(
        1, ge=1, le=100,
        description="a cell with fewer points is null (paper: null = no points) and is read from a coarser level",
    )
    min_points_for_variance: int | None = Field(
        None, ge=1, le=100,
        description="a cell with fewer points has no roughness (M_r, eq. 2) of its own and reads it from the "
                    "finest coarser level with enough; ≥ min_points_per_cell. None: min_points_per_cell, the "
                    "paper's rule (where that is 1, one point reads as a variance of 0: perfectly smooth)",
    )
    unobserved_elevation_m: float = Field(
        0.0, ge=-50.0, le=50.0,
        description="pre-fill of the coarsest level (paper: 'blank values'): the height of the ground the "
                    "vehicle stands on, so unseen ground reads as level ground",
    )

    @pydantic.model_validator(mode="after")
    def _variance_needs_a_mean(self) -> "StatisticsConfig":
        if self.min_points_for_variance is not None and self.min_points_for_variance < self.min_points_per_cell:
            raise ValueError(f"min_points_for_variance ({self.min_points_for_variance}) must be at least "
                             f"min_points_per_cell ({self.min_points_per_cell}): a cell without a mean has no variance")
        return self


class ObstacleConfig(StrictModel):
    max_difference_threshold_m: float = Field(
        0.3, gt=0.0, le=5.0,
        description="ε_threshold of §3.1c for a fine cell: a step of 0.3 m in 0.5 m (60 % grade) is more than "
                    "the tracks climb and near the ground clearance",
    )
    scale_with_cell_size: bool = Field(
        True, description="a cell filled from a level k times coarser uses k · ε_threshold: on the same slope "
                          "its max difference is k times larger, and an unscaled threshold would mark every "
                          "distant slope as an obstacle",
    )


class PotentialFieldConfig(StrictModel):
    """Eqs. 3–5. θ and η are the paper's; d* and D* it leaves open."""

    theta: float = Field(0.2, gt=0.0, le=100.0, description="attractive gain θ (paper: 0.2)")
    eta: float = Field(50.0, gt=0.0, le=1e4, description="repulsive gain η (paper: 50)")
    attractive_switch_m: float = Field(
        10.0, gt=0.0, le=500.0,
        description="d* of eq. 4: quadratic within 10 m of the guide point (the last 1–2 s of the horizon), "
                    "conic beyond so the far field does not dwarf the repulsion",
    )
    repulsive_range_m: float = Field(
        2.0, gt=0.0, le=50.0,
        description="D* of eq. 5: obstacles repel within 2 m — the vehicle's half width (1.2 m) plus a margin",
    )


class MomentumConfig(StrictModel):
    """Eqs. 6–7."""

    zeta: float = Field(42.0, gt=0.0, le=1e4, description="ζ (paper: 42)")
    horizon_s: float = Field(
        6.0, gt=0.0, le=60.0,
        description="distance unit of eq. 6: positions are divided by the prediction horizon (6 s), so the "
                    "momentum crosses zero at |p| = |v| · 6 s, the distance covered in the horizon",
    )
    min_speed_mps: float = Field(
        0.1, gt=0.0, le=5.0,
        description="eq. 6 divides by |v|: below this speed |v| is held at it, along the motion (or straight "
                    "ahead at standstill), so the map stays finite and continuous when starting off",
    )


class AccumulationConfig(StrictModel):
    scans: int = Field(
        1, ge=1, le=50,
        description="K: the last K scans, ego-motion compensated (paper: 1). The default stays 1: consecutive "
                    "scans placed with the estimated pose disagree on a cell's height by more than smooth "
                    "ground's own spread, so accumulating them makes M_r worse (docs/weights.md)",
    )


class MapConfig(StrictModel):
    grid: GridConfig = GridConfig()
    statistics: StatisticsConfig = StatisticsConfig()
    obstacle: ObstacleConfig = ObstacleConfig()
    potential_field: PotentialFieldConfig = PotentialFieldConfig()
    momentum: MomentumConfig = MomentumConfig()
    accumulation: AccumulationConfig = AccumulationConfig()
