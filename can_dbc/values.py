"""Named values of the DBC's enumerated signals and bit-flag fields, for code that reads or writes them.

The ``IntEnum`` members mirror the DBC ``VAL_`` tables exactly (tests/can checks every one, so the
two cannot drift). ``VehicleFault`` mirrors the bit assignment of ``VEHICLE_STATUS.VEHICLE_FAULTS``
in docs/can_protocol.md (a DBC value table cannot describe bit flags).
"""

from __future__ import annotations

from collections.abc import Mapping
from enum import IntEnum, IntFlag
from types import MappingProxyType


class EstopSource(IntEnum):
    """``ESTOP.ESTOP_SOURCE``."""

    NONE = 0
    REMOTE = 1
    BUTTON = 2
    ECU = 3


class OperatorRequest(IntEnum):
    """``OPERATOR_REQUEST.REQUEST``: the button an operator holds (NONE: none). The controller acts on a
    change to one of the other three; ``offroad ctl`` makes the same requests over the control socket."""

    NONE = 0
    ENGAGE = 1
    DISENGAGE = 2
    RESET_ESTOP = 3


class Enable(IntEnum):
    """``TRACK_SPEED_CMD.ENABLE``."""

    INACTIVE = 0
    ACTIVE = 1


class GateState(IntEnum):
    """``CONTROLLER_HEARTBEAT.GATE_STATE``: the controller's safety-gate state."""

    DISENGAGED = 0
    ENGAGED = 1
    SOFT_STOP = 2
    ESTOP = 3


class DriveMode(IntEnum):
    """``VEHICLE_STATUS.DRIVE_MODE``."""

    MANNED = 0
    UNMANNED = 1
    ESTOP = 2


class FixType(IntEnum):
    """``GNSS_STATUS.FIX_TYPE`` (NMEA GGA quality; 3 is not used)."""

    NO_FIX = 0
    GPS = 1
    DGPS = 2
    RTK_FIXED = 4
    RTK_FLOAT = 5


# docs/can_protocol.md: the vehicle ECU zeroes its targets once no valid TRACK_SPEED_CMD arrived for this long
ECU_COMMAND_TIMEOUT_NS = 100_000_000


class VehicleFault(IntFlag):
    """``VEHICLE_STATUS.VEHICLE_FAULTS`` bit flags."""

    DRIVE_LEFT = 1 << 0
    DRIVE_RIGHT = 1 << 1
    COMMAND_TIMEOUT = 1 << 2
    COMMAND_CRC = 1 << 3
    OVERTEMP = 1 << 4


# (message, signal) -> enum, for checks and for code that walks the DBC.
SIGNAL_ENUMS: Mapping[tuple[str, str], type[IntEnum]] = MappingProxyType({
    ("ESTOP", "ESTOP_SOURCE"): EstopSource,
    ("OPERATOR_REQUEST", "REQUEST"): OperatorRequest,
    ("TRACK_SPEED_CMD", "ENABLE"): Enable,
    ("CONTROLLER_HEARTBEAT", "GATE_STATE"): GateState,
    ("VEHICLE_STATUS", "DRIVE_MODE"): DriveMode,
    ("GNSS_STATUS", "FIX_TYPE"): FixType,
})
