"""Vehicle geometry and limits (docs/design.md §4), shared by the simulator and the onboard runtime.

Hard caps are validated twice: the per-field bounds below are the *absolute* limits in code (no
configuration file may exceed them); a deployment chooses values within them.
"""

from __future__ import annotations

import pydantic
from pydantic import Field

from foundation.config import StrictModel

# Absolute limits in code (docs/design.md §4): a file may lower, never raise, these.
ABSOLUTE_MAX_SPEED_MPS = 12.0
ABSOLUTE_MAX_ACCEL_MPS2 = 4.0
ABSOLUTE_MAX_JERK_MPS3 = 20.0
ABSOLUTE_MAX_TRACK_SPEED_DIFFERENCE_MPS = 8.0
ABSOLUTE_MAX_ROLL_DEG = 35.0  # a tracked vehicle's static tip-over starts beyond ~40°; the guard must act before
ABSOLUTE_MAX_PITCH_DEG = 40.0


class VehicleGeometry(StrictModel):
    """Tracked vehicle body. Defaults: the simulated platform, a ~4 m × 2.4 m, ~3 t tracked vehicle."""

    length_m: float = Field(4.0, gt=1.0, le=12.0)
    width_m: float = Field(2.4, gt=0.8, le=4.0)
    body_height_m: float = Field(0.9, gt=0.2, le=3.0)
    mass_kg: float = Field(3000.0, gt=100.0, le=60000.0)
    track_gauge_m: float = Field(2.0, gt=0.5, le=4.0, description="centre-to-centre distance B of the tracks")
    road_wheels_per_side: int = Field(6, ge=2, le=12)
    road_wheel_radius_m: float = Field(0.3, gt=0.05, le=1.0)
    ground_clearance_m: float = Field(0.35, gt=0.05, le=1.5)
    lidar_height_m: float = Field(1.9, gt=0.3, le=5.0, description="LiDAR origin above ground at rest")
    lidar_forward_m: float = Field(0.8, ge=-6.0, le=6.0, description="LiDAR origin ahead of the body centre")

    @pydantic.model_validator(mode="after")
    def _gauge_fits(self) -> "VehicleGeometry":
        if self.track_gauge_m >= self.width_m:
            raise ValueError(f"track_gauge_m ({self.track_gauge_m}) must be smaller than width_m ({self.width_m})")
        return self


class VehicleLimits(StrictModel):
    """Drive limits. Top speed 30 km/h = 8.33 m/s (paper §5.1.2)."""

    max_speed_mps: float = Field(30.0 / 3.6, gt=0.0, le=ABSOLUTE_MAX_SPEED_MPS)
    max_track_speed_mps: float = Field(30.0 / 3.6, gt=0.0, le=ABSOLUTE_MAX_SPEED_MPS)
    max_accel_mps2: float = Field(1.5, gt=0.0, le=ABSOLUTE_MAX_ACCEL_MPS2)
    max_jerk_mps3: float = Field(5.0, gt=0.0, le=ABSOLUTE_MAX_JERK_MPS3)
    max_track_speed_difference_mps: float = Field(
        4.0, gt=0.0, le=ABSOLUTE_MAX_TRACK_SPEED_DIFFERENCE_MPS,
        description="|v_right − v_left| cap: 4 m/s over a 2 m gauge is a 2 rad/s turn",
    )
    max_roll_deg: float = Field(
        25.0, gt=0.0, le=ABSOLUTE_MAX_ROLL_DEG,
        description="the INS roll beyond which the gate stops (SOFT_STOP) and refuses to engage: the planner's "
                    "roll limit reads the map, this one the vehicle")
    max_pitch_deg: float = Field(
        38.0, gt=0.0, le=ABSOLUTE_MAX_PITCH_DEG,
        description="the INS pitch beyond which the gate stops and refuses to engage: a long tracked vehicle tips "
                    "over lengthwise far later than sideways; the simulator's undulate hills reach 35° (set it to "
                    "the vehicle's rated gradient)")


class VehicleConfig(StrictModel):
    """The vehicle section of every configuration file."""

    geometry: VehicleGeometry = VehicleGeometry()
    limits: VehicleLimits = VehicleLimits()
