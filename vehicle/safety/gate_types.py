"""The safety gate's inputs, outputs, states and fault bits (vehicle/safety/gate.py)."""

from __future__ import annotations

from dataclasses import dataclass, field
from enum import IntFlag

from can_dbc.values import DriveMode, GateState, VehicleFault

__all__ = ["DriveMode", "GateFault", "GateInputs", "GateOutput", "GateState", "STOPPING_VEHICLE_FAULTS",
           "VehicleFault"]


class GateFault(IntFlag):
    """``CONTROLLER_HEARTBEAT.FAULTS`` (16 bits): the conditions present *this cycle* (not latched; the
    events say when each started). A flag is set in every state, so an operator sees why an engage
    would be refused before pressing the button."""

    INPUTS_INVALID = 1 << 0  # a required CAN input stale or invalid
    ESTIMATOR_UNHEALTHY = 1 << 1
    ESTIMATOR_DEGRADED = 1 << 2
    PLAN_STALE = 1 << 3
    ESTOP_ACTIVE = 1 << 4  # the ESTOP message says active
    DRIVE_MODE_ESTOP = 1 << 5  # VEHICLE_STATUS.DRIVE_MODE is ESTOP
    DRIVE_MODE_INVALID = 1 << 6  # a drive mode outside the DBC table (treated as ESTOP)
    BUS_LOST = 1 << 7
    REQUEST_NON_FINITE = 1 << 8  # a requested setpoint was NaN / inf / not a number
    REQUEST_LIMITED = 1 << 9  # a requested setpoint was changed by a cap (speed, difference, accel, jerk)
    STOP_RAMP_ERROR = 1 << 10  # ruckig failed in the soft-stop ramp; linear fallback used
    ATTITUDE_LIMIT = 1 << 11  # the INS roll or pitch beyond the limits, or not known
    IMMOBILISED = 1 << 12  # the tracks drive, the vehicle does not move (vehicle/safety/immobilisation.py)
    VEHICLE_FAULT = 1 << 13  # the vehicle's ECU reports it is not following the commands (STOPPING_VEHICLE_FAULTS)
    BUS_INTEGRITY = 1 << 14  # a stream that cannot be trusted: a second sender on its id, or one kept rejected


# VEHICLE_STATUS.VEHICLE_FAULTS bits that say the vehicle is not following the commands: a drive, its
# temperature, or the ECU's own command timeout (it zeroed its targets after 100 ms without a valid command:
# a controller that stalled — a frozen process, a starved host — or a bus that lost its commands). Each makes
# the gate's setpoint a fiction: the vehicle is braking on its own, so a jerk-limited ramp down from the
# setpoint would first drive it back up to it. Every bit outside the DBC's table counts too (fail-safe).
# Not COMMAND_CRC: the ECU latches it for one corrupted command frame that it rejected, and the next
# valid one replaced (a lost stream of them is a COMMAND_TIMEOUT).
STOPPING_VEHICLE_FAULTS = 0xFF & ~int(VehicleFault.COMMAND_CRC)


@dataclass(frozen=True)
class GateInputs:
    """One cycle's view of the world.

    Flags are read *fail-safe*: a permissive flag (``inputs_valid``, ``estimator_healthy``,
    ``plan_fresh``, ``bus_alive``, ``engage_request``) counts only when it is exactly True; a hazard
    flag (``estimator_degraded``, ``estop_active``, ``immobilised``) is taken as set unless it is exactly False, and
    ``vehicle_faults`` that is not an int in 0…255 counts as every fault. So a None or a garbage value never
    permits motion. ``drive_mode`` is a ``DriveMode`` or its int value;
    anything else is treated as ESTOP. ``inputs_detail``, ``plan_detail`` and ``estimator_detail`` only say,
    in the reason of a stop or a refused engage, which input is stale, why the plan is not fresh and why the
    estimator is unhealthy.
    """

    drive_mode: DriveMode | int
    inputs_valid: bool
    estimator_healthy: bool
    estimator_degraded: bool
    plan_fresh: bool
    estop_active: bool
    bus_alive: bool
    engage_request: bool
    requested_left_mps: float
    requested_right_mps: float
    roll_rad: float | None  # the INS attitude (ATTITUDE feedback); None or non-finite: not known,
    pitch_rad: float | None  # which counts as beyond the limits (no default: a caller cannot forget it)
    immobilised: bool  # the tracks drive and the vehicle does not move (vehicle/safety/immobilisation.py)
    vehicle_faults: int | None  # VEHICLE_STATUS.VEHICLE_FAULTS, VehicleFault bits (None: not known)
    inputs_detail: str = ""  # e.g. "IMU_RATES 41 ms old (limit 30 ms)"; never read as a flag
    plan_detail: str = ""  # e.g. "newest plan 412 ms old (limit 300 ms)", "tracker: off the trajectory: …"
    estimator_detail: str = ""  # e.g. "stale: imu"
    immobilised_detail: str = ""  # e.g. "tracks at 1.45 / 1.88 m/s for 3.0 s, the vehicle moving 0.02 m/s …"
    vehicle_fault_detail: str = ""  # e.g. "inferred: this cycle came 1515 ms after the last, the ECU's …"
    bus_integrity: str = ""  # non-empty: which streams cannot be trusted and why (RxValidator.integrity_faults)
    estop_silence: str = ""  # non-empty: the e-stop unit is silent and counts as pressed ([safety] estop_silence)
    disengage_request: bool = False  # an operator's disengage, this cycle only (exactly True counts)
    estop_reset_request: bool = False  # an operator's e-stop reset, this cycle only (exactly True counts)


@dataclass(frozen=True)
class GateOutput:
    """The command to send. ``enable`` is the ``TRACK_SPEED_CMD.ENABLE`` bit; ``events`` are (name,
    detail) pairs of this cycle (transitions, refused engages, rejected requests); ``faults`` is the
    ``GateFault`` bit set for the heartbeat."""

    state: GateState
    left_mps: float
    right_mps: float
    enable: bool
    events: list[tuple[str, str]] = field(default_factory=list)
    faults: int = 0
