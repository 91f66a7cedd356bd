"""Configuration of the simulated human driver (docs/design.md §6): its hidden preferences and habits.

The weights are hidden: the simulator uses them to drive, the recording keeps them only on a separate
ground-truth channel, and nothing that learns reads them. Default: the paper's table of human-like
weights, one row per scenario kind, used per terrain class under the vehicle.
"""

from __future__ import annotations

from pydantic import Field, field_validator

from foundation.config import StrictModel
from planning.paper_weights import PAPER_WEIGHTS
from sim_bridge.terrain.scenario import TerrainClass

CLASS_NAMES = tuple(c.name.lower() for c in TerrainClass)


class HumanConfig(StrictModel):
    weights: dict[str, tuple[float, float, float, float]] = Field(
        default_factory=lambda: dict(PAPER_WEIGHTS),
        description="hidden (w_h, w_r, w_Γ, w_s) per terrain class (base, ramp, cross, long_curve, undulate, rough)")
    temperature: float = Field(
        0.05, gt=0.0, le=10.0,
        description="Boltzmann rationality: P(path) ∝ exp(−f / temperature), f = w·J in normalised cost units "
                    "(the J are O(1)); 0.05: a path 0.1 worse is chosen e⁻² ≈ 14 % as often")
    reaction_delay_s: float = Field(0.4, ge=0.0, le=2.0, description="decisions use the state this long ago")
    decision_period_s: float = Field(0.5, gt=0.0, le=5.0, description="a new path is chosen this often")
    horizon_s: float = Field(6.0, gt=0.0, le=20.0, description="the paths it weighs cover this long")
    lateral_offsets_m: tuple[float, ...] = Field(
        tuple(float(d) for d in range(-12, 13, 2)), min_length=1,
        description="its own trajectory family: end offsets from the route (Frenet lanes), not our primitives")
    blend_lengths_m: tuple[float, ...] = Field((12.0, 24.0), min_length=1,
                                               description="distance over which a path moves to its lane")
    cruise_speed_mps: float = Field(5.0, gt=0.0, le=8.0)
    min_speed_mps: float = Field(1.5, gt=0.0, le=8.0)
    uphill_slowdown: float = Field(
        4.0, ge=0.0, le=20.0,
        description="speed × 1/(1 + k_up·g⁺ + k_down·g⁻), g± the mean climbing / descending grade along the path "
                    "ahead (terrain_speed.py): a 30 % climb at k_up = 4 → 0.45 × cruise")
    downhill_slowdown: float = Field(
        1.0, ge=0.0, le=20.0, description="k_down of the same factor: a 30 % descent at k_down = 1 → 0.77 × cruise")
    roughness_slowdown_per_m: float = Field(
        3.0, ge=0.0, le=100.0, description="speed × 1/(1 + k·σ_z ahead): 10 cm roughness at k = 3 → 0.77 × cruise")
    accel_mps2: float = Field(0.8, gt=0.0, le=3.0)
    steering_noise_radps: float = Field(
        0.03, ge=0.0, le=1.0, description="tracking noise: a slowly varying yaw-rate error (Ornstein-Uhlenbeck σ)")
    steering_noise_tau_s: float = Field(1.0, gt=0.0, le=10.0)
    lookahead_s: float = Field(1.2, gt=0.0, le=5.0, description="pure pursuit look-ahead time (≥ 3 m)")
    seed: int = 0

    @field_validator("weights")
    @classmethod
    def _weights_cover_every_class(cls, w):
        missing = sorted(set(CLASS_NAMES) - set(w))
        unknown = sorted(set(w) - set(CLASS_NAMES))
        if missing or unknown:
            raise ValueError(f"weights need exactly the classes {', '.join(CLASS_NAMES)}; missing {missing}, "
                             f"unknown {unknown}")
        for name, row in w.items():
            if min(row) < 0 or sum(row) <= 0:
                raise ValueError(f"weights[{name}] = {row}: need 4 values ≥ 0 with a positive sum")
        return w

    def weights_for(self, terrain_class: int) -> tuple[float, float, float, float]:
        """The hidden weights of a terrain class, normalised to sum 1."""
        row = self.weights[TerrainClass(int(terrain_class)).name.lower()]
        total = sum(row)
        return tuple(w / total for w in row)
