"""Gains and limits of the trajectory tracker (vehicle/control/trajectory_tracker.py), one place.

The law is Kanayama's tracking controller (Kanayama, Kimura, Miyazaki, Noguchi 1990, "A stable
tracking control method for an autonomous mobile robot"), Lyapunov-stable for k_x, k_y, k_ψ > 0:

    v = v_r cos e_ψ + k_x e_x
    ω = ω_r + v_r (k_y e_y + k_ψ sin e_ψ)

with (e_x, e_y) the reference position in the vehicle frame (x forward, y left) and e_ψ = ψ_r − ψ.
Linearised about the reference at speed v_r the lateral error obeys ë_y + v_r k_ψ ė_y + v_r² k_y e_y = 0:
in *distance* travelled its natural wavenumber is √k_y and its damping ratio k_ψ / (2 √k_y), so the
gains below give a critically damped path convergence with a 1 / √k_y ≈ 3.3 m length constant at
every speed (a 1 m offset is below 0.05 m after ~20 m).
"""

from __future__ import annotations

from pydantic import Field

from foundation.config import StrictModel
from foundation.rates import NS_PER_S, rate


class TrackerConfig(StrictModel):
    k_along_per_s: float = Field(
        0.8, gt=0.0, le=10.0,
        description="k_x: speed correction per metre of along-track error (1/s); 0.8: a 1 m lag adds 0.8 m/s",
    )
    k_cross_per_m2: float = Field(
        0.09, gt=0.0, le=10.0,
        description="k_y (1/m²): √0.09 = 0.3 /m, a 3.3 m convergence length constant",
    )
    k_heading_per_m: float = Field(
        0.6, gt=0.0, le=20.0,
        description="k_ψ (1/m): 2 √k_y = 0.6 for critical damping",
    )
    max_plan_age_s: float = Field(
        rate("planner").stale_after_ns / NS_PER_S, gt=0.0, le=10.0,
        description="a trajectory stamped longer ago than this is stale (default: 3 planner periods, 0.3 s)",
    )
    max_future_stamp_s: float = Field(
        0.05, ge=0.0, le=1.0,
        description="a stamp this far in the future is tolerated (clock granularity); beyond: refused",
    )
    max_position_error_m: float = Field(
        5.0, gt=0.0, le=50.0,
        description="farther than this from the reference point the tracker refuses (ok=False): the plan no "
                    "longer starts where the vehicle is; 5 m is twice the vehicle width",
    )
