"""Configuration of the behaviour-primitive library (paper §4.3.1): bins, behaviours, horizon, the two
vehicle models' limits and the solver settings. Every value is validated; every choice the paper leaves
open is explained next to its field.

The paper (§4.3.1) states the problem — min g(s, u) s.t. ṡ = f(s, u), behaviour constraints β_e, bounds U,
smooth-transition constraints T — but neither its bins nor its behaviours; the choices below are ours.
"""

from __future__ import annotations

from typing import Literal

import pydantic
from pydantic import Field

from foundation.config import StrictModel
from foundation.vehicle_config import VehicleGeometry, VehicleLimits

VehicleName = Literal["tracked", "wheeled"]
VEHICLE_NAMES: tuple[str, ...] = ("tracked", "wheeled")

BehaviourName = Literal[
    "keep", "accelerate", "decelerate", "stop",
    "turn_left", "turn_right", "turn_left_sharp", "turn_right_sharp",
    "shift_left", "shift_right", "accelerate_strong", "decelerate_strong",
]
ALL_BEHAVIOURS: tuple[str, ...] = tuple(BehaviourName.__args__)


class _ControlRateWeighted(StrictModel):
    """A model config with objective weights of its two control rates (checked positive)."""

    @pydantic.field_validator("control_rate_weights", check_fields=False)
    @classmethod
    def _positive_weights(cls, w: tuple[float, float]) -> tuple[float, float]:
        if not all(0.0 < x <= 1e6 for x in w):
            raise ValueError(f"control_rate_weights {w} must be in (0, 1e6]")
        return w


class TrackedModelConfig(_ControlRateWeighted):
    """Skid-steer kinematics (vehicle_models.tracked_model). Track speed, acceleration and jerk caps and the
    gauge B come from the vehicle configuration; what the vehicle configuration does not hold is here."""

    limits: VehicleLimits = VehicleLimits()
    geometry: VehicleGeometry = VehicleGeometry()
    slip_factor: float = Field(
        0.1, ge=0.0, lt=0.9,
        description="s in ω = (v_r − v_l)/B · (1 − s): the yaw rate a track speed difference yields; 0.1 is a "
                    "firm soil value — on sand the tracks need more speed difference for the same turn",
    )
    max_lateral_accel_mps2: float = Field(
        3.0, gt=0.0, le=8.0, description="|v²κ| cap: 3 m/s² keeps a 3 t tracked vehicle well inside rollover",
    )
    max_curvature_per_m: float = Field(
        0.5, gt=0.0, le=5.0,
        description="|κ| cap of the library (radius 2 m) while steering between bins; a pivot turn is no primitive",
    )
    max_curvature_rate_per_ms: float = Field(
        0.5, gt=0.0, le=10.0, description="|dκ/dt| cap in 1/(m·s); at speed the track-acceleration cap binds first",
    )
    control_rate_weights: tuple[float, float] = Field(
        (1.0, 400.0),
        description="objective weights of (da/dt)² and (dσ/dt)²: a typical jerk of 1 m/s³ and a typical "
                    "curvature-rate change of 0.05 1/(m·s²) then cost alike",
    )


class WheeledModelConfig(_ControlRateWeighted):
    """Kinematic bicycle (vehicle_models.wheeled_model), rear-axle reference point. Speed, acceleration and
    jerk caps come from the vehicle configuration's limits."""

    limits: VehicleLimits = VehicleLimits()
    wheelbase_m: float = Field(2.8, gt=0.5, le=8.0)
    max_steering_angle_rad: float = Field(0.6, gt=0.05, lt=1.2, description="|δ| cap (≈ 34°): κ_max = tan δ / L")
    max_steering_rate_radps: float = Field(0.5, gt=0.01, le=5.0, description="|dδ/dt| cap of the steering actuator")
    max_lateral_accel_mps2: float = Field(3.0, gt=0.0, le=8.0, description="|v²κ| cap")
    control_rate_weights: tuple[float, float] = Field(
        (1.0, 10.0),
        description="objective weights of (da/dt)² and (d²δ/dt²)²: a jerk of 1 m/s³ and a steering "
                    "acceleration of 0.3 rad/s² cost alike",
    )


class SolverConfig(StrictModel):
    """Transcription and IPOPT settings (see transcription.py for why RK4 inside, CVODES as verifier)."""

    rk4_substeps: int = Field(4, ge=1, le=20, description="RK4 steps per 0.1 s shooting interval")
    ipopt_max_iter: int = Field(300, ge=10, le=5000)
    ipopt_tol: float = Field(1e-9, gt=0.0, le=1e-4)
    verify_position_tolerance_m: float = Field(
        0.01, gt=0.0, le=0.1, description="CVODES re-integration vs stored samples: max |Δ(x, y)| (issue #5: 1 cm)",
    )
    verify_bound_tolerance: float = Field(
        1e-4, gt=0.0, le=1e-2,
        description="a bound counts as kept when exceeded by at most this fraction of max(1, |bound|): IPOPT "
                    "holds the bounds at the samples and RK4 sub-steps, and between them a product such as v²κ "
                    "riding its bound bulges by ~1e-5 m/s² (measured 2.4e-6 relative), plus float32 storage",
    )
    verify_fine_steps: int = Field(10, ge=1, le=100, description="CVODES output points per interval for bound checks")


class PrimitiveConfig(StrictModel):
    """Bins, behaviours and horizon of the library.

    Speed bins: 0, 1, …, 7 m/s and the top speed 30 km/h = 8.33 m/s (paper §5.1.2); the library holds no
    reversing. Curvature bins: straight, gentle (0.04 1/m, radius 25 m) and sharp (0.1 1/m, radius 10 m)
    either way. With the default limits the gentle bin is drivable up to 7 m/s (the outer track reaches
    v (1 + B'κ) ≤ 8.33 m/s below 7.98 m/s) and the sharp bin up to 5 m/s (v²κ ≤ 3 m/s² below 5.48 m/s);
    the combinations beyond are kept in the library as infeasible and named in the build report. At the
    top speed only straight driving is feasible: the outer track cannot run faster than the top speed.
    """

    speed_bins_mps: tuple[float, ...] = Field((0.0, 1.0, 2.0, 3.0, 4.0, 5.0, 6.0, 7.0, 30.0 / 3.6), min_length=1)
    curvature_bins_per_m: tuple[float, ...] = Field((-0.1, -0.04, 0.0, 0.04, 0.1), min_length=1)
    behaviours: tuple[BehaviourName, ...] = Field(ALL_BEHAVIOURS, min_length=1)
    duration_s: float = Field(3.0, gt=0.0, le=20.0)
    sample_period_s: float = Field(0.1, gt=0.0, le=1.0)
    lateral_shift_m: float = Field(1.0, gt=0.0, le=5.0, description="offset of shift_left/shift_right from the keep arc")
    tracked: TrackedModelConfig = TrackedModelConfig()
    wheeled: WheeledModelConfig = WheeledModelConfig()
    solver: SolverConfig = SolverConfig()

    @pydantic.model_validator(mode="after")
    def _consistent(self) -> "PrimitiveConfig":
        for name, bins in (("speed_bins_mps", self.speed_bins_mps), ("curvature_bins_per_m", self.curvature_bins_per_m)):
            if any(b <= a for a, b in zip(bins, bins[1:])):
                raise ValueError(f"{name} {bins} must be strictly increasing")
        if self.speed_bins_mps[0] != 0.0 or self.speed_bins_mps[-1] > 12.0:
            raise ValueError(f"speed_bins_mps {self.speed_bins_mps} must start at 0 (stop) and end at ≤ 12 m/s")
        if 0.0 not in self.curvature_bins_per_m:
            raise ValueError(f"curvature_bins_per_m {self.curvature_bins_per_m} must contain 0 (straight)")
        if max(abs(k) for k in self.curvature_bins_per_m) > 2.0:
            raise ValueError(f"curvature_bins_per_m {self.curvature_bins_per_m} must lie within ±2 1/m")
        if len(set(self.behaviours)) != len(self.behaviours):
            raise ValueError(f"behaviours {self.behaviours} repeat a name")
        steps = self.duration_s / self.sample_period_s
        if abs(steps - round(steps)) > 1e-9:
            raise ValueError(f"duration_s ({self.duration_s}) must be a whole number of sample_period_s "
                             f"({self.sample_period_s})")
        return self

    @property
    def intervals(self) -> int:
        """Number of control intervals N − 1 (30 for 3 s at 0.1 s)."""
        return int(round(self.duration_s / self.sample_period_s))
