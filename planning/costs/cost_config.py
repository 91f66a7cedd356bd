"""Configuration of the four costs (paper §4.1) and of their normalisation.

The paper fixes w_d = 0.8 and w_θ = 0.2 (eq. 13) and nothing else; every other value is our choice,
explained next to its field.
"""

from __future__ import annotations

from typing import Literal

from pydantic import Field

from foundation.config import StrictModel


class HeightCostConfig(StrictModel):
    min_chord_m: float = Field(
        1e-3, gt=0.0, le=0.5,
        description="eq. 9 divides by |G_{k+1} − G_{k−1}|: where the vehicle moves less than 1 mm over two "
                    "steps it stands still, climbs nothing, and the point's slope is 0 (not 0/0)",
    )


class DeviationCostConfig(StrictModel):
    """Eqs. 12–13."""

    distance_weight: float = Field(0.8, ge=0.0, le=10.0, description="w_d (paper: 0.8), per metre")
    heading_weight: float = Field(0.2, ge=0.0, le=10.0, description="w_θ (paper: 0.2), per radian")
    points: int = Field(
        12, ge=1, le=200,
        description="N_p (paper: not given): points n = 0 … N_p, equidistant in arc length; 12 puts one every "
                    "0.5 s at constant speed over the 6 s horizon",
    )
    lookup_cell_m: float = Field(
        0.5, ge=0.05, le=5.0,
        description="cell of the nearest-route-segment lookup grid; the distance itself is exact to the chosen "
                    "segment",
    )
    route_step_m: float = Field(
        1.0, ge=0.05, le=20.0,
        description="the route is resampled to segments of about this length between its corners (dense GPS "
                    "tracks and sparse waypoints alike), so ±refine_segments spans ±2 m along it",
    )
    lookup_margin_m: float = Field(
        10.0, ge=0.0, le=200.0, description="the lookup grid covers the map plus this margin on every side",
    )
    refine_segments: int = Field(
        2, ge=0, le=20,
        description="segments either side of the looked-up one also tried: ±2 × 1 m covers the along-route "
                    "uncertainty of the grid lookup near the route (measured: exact within 5 m of it)",
    )


class NormalisationConfig(StrictModel):
    """How the four columns are made comparable before f = w·J (docs/design.md §2: the paper's tables are O(1)).

    "scale" (default): J_k / s_k with a fixed physical scale per cost — the value at which that cost is
    "one unit bad". A fixed scale keeps a column's meaning across frames and candidates: on flat ground
    every J_h is ≈ 0 and stays ≈ 0, so w_h cannot turn sensor noise into a decision, and the weight
    learner (which fits w over a window of N frames) sees the same units in every frame.
    "minmax": (J_k − min_k)/max(max_k − min_k, min_range_fraction · s_k) over the valid candidates of
    this call — every column spans [0, 1] where it varies, the floor stops a spread of noise from being
    stretched to a full unit. "none": the raw values.
    """

    mode: Literal["scale", "minmax", "none"] = "scale"
    height_scale: float = Field(
        0.3, gt=0.0, le=10.0, description="J_h (mean |slope|): 0.3 ≈ a steady 17° grade, about half the "
                                         "tracked vehicle's climbing limit")
    roughness_scale_m2: float = Field(
        0.01, gt=0.0, le=10.0, description="J_r (mean cell variance of z): 0.01 m² = 10 cm standard deviation")
    deviation_scale: float = Field(
        0.4, gt=0.0, le=100.0, description="J_Γ: 0.4 ≈ a steady 1.5 m offset with aligned heading "
                                          "(0.8 · 1.5 m · mean g = 0.8 · 1.5 · 0.340 = 0.41 at N_p = 12)")
    smoothness_scale_per_m: float = Field(
        0.1, gt=0.0, le=100.0, description="J_s (∫κ² ds): 0.1 /m ≈ 25 m driven on a 16 m radius")
    min_range_fraction: float = Field(
        0.05, gt=0.0, le=1.0, description="minmax only: the smallest spread stretched to [0, 1], × scale")

    @property
    def scales(self) -> tuple[float, float, float, float]:
        return (self.height_scale, self.roughness_scale_m2, self.deviation_scale, self.smoothness_scale_per_m)


class CostConfig(StrictModel):
    height: HeightCostConfig = HeightCostConfig()
    deviation: DeviationCostConfig = DeviationCostConfig()
    normalisation: NormalisationConfig = NormalisationConfig()


class CostInputError(ValueError):
    """A malformed input to the costs: candidate arrays of the wrong shape, a non-finite map layer, a
    route that is no polyline, weights that are negative, non-finite or all zero. Raised before any
    cost is computed; non-finite *candidate* values are not errors but rejected rows (see CostReport)."""
