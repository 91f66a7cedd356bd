"""The gate's own check of the drive limits against the absolute limits in code (docs/design.md §4).

``VehicleLimits`` already bounds every field when it is validated; the gate checks again because a
model can be built without validation (``model_construct``) or its bounds edited later, and the
gate is the last place before the actuators. The track-speed cap must also fit the command signal
(``TRACK_SPEED_CMD.LEFT/RIGHT_SPEED_CMD``: ±10 m/s in the DBC), or a command would be saturated by the
packer — a silent wrong value.
"""

from __future__ import annotations

import math

from foundation.vehicle_config import (
    ABSOLUTE_MAX_ACCEL_MPS2,
    ABSOLUTE_MAX_JERK_MPS3,
    ABSOLUTE_MAX_PITCH_DEG,
    ABSOLUTE_MAX_ROLL_DEG,
    ABSOLUTE_MAX_SPEED_MPS,
    ABSOLUTE_MAX_TRACK_SPEED_DIFFERENCE_MPS,
    VehicleLimits,
)

# The range of TRACK_SPEED_CMD.LEFT_SPEED_CMD / RIGHT_SPEED_CMD in can_dbc/tracked_vehicle.dbc
# (tests/safety checks it against the DBC, so the two cannot drift).
COMMAND_RANGE_MPS = 10.0


class GateLimitsError(ValueError):
    """A drive limit is missing, not finite, not positive or beyond its absolute cap; the message names it."""


def check_limits(limits: VehicleLimits) -> None:
    """Raise ``GateLimitsError`` naming the first field out of range; return None when all are within."""
    if not isinstance(limits, VehicleLimits):
        raise GateLimitsError(f"limits must be a VehicleLimits, got {type(limits).__name__}")
    caps = {
        "max_speed_mps": ABSOLUTE_MAX_SPEED_MPS,
        "max_track_speed_mps": min(ABSOLUTE_MAX_SPEED_MPS, COMMAND_RANGE_MPS),
        "max_accel_mps2": ABSOLUTE_MAX_ACCEL_MPS2,
        "max_jerk_mps3": ABSOLUTE_MAX_JERK_MPS3,
        "max_track_speed_difference_mps": ABSOLUTE_MAX_TRACK_SPEED_DIFFERENCE_MPS,
        "max_roll_deg": ABSOLUTE_MAX_ROLL_DEG,
        "max_pitch_deg": ABSOLUTE_MAX_PITCH_DEG,
    }
    for name, cap in caps.items():
        value = getattr(limits, name, None)
        if isinstance(value, bool) or not isinstance(value, (int, float)):
            raise GateLimitsError(f"limits.{name} must be a number, got {value!r}")
        if not (math.isfinite(value) and 0.0 < value <= cap):
            raise GateLimitsError(f"limits.{name} = {value!r} is outside (0, {cap}] (absolute limit in code)")
