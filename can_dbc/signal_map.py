"""The signal map: which of a vehicle's CAN messages and signals carry each of the controller's (TOML).

The controller speaks the messages of its own protocol (can_dbc/tracked_vehicle.dbc: TRACK_SPEED_CMD,
CONTROLLER_HEARTBEAT, VEHICLE_STATUS, ESTOP, OPERATOR_REQUEST, the IMU and GNSS messages) in SI units. A
vehicle speaks its own DBC. The map ties the two, signal by signal::

    [messages.TRACK_SPEED_CMD.signals]
    LEFT_SPEED_CMD  = { message = "TORQUE_CMD", signal = "TORQUE_L", factor = 100.0 }
    RIGHT_SPEED_CMD = { message = "TORQUE_CMD", signal = "TORQUE_R", factor = 100.0 }
    ENABLE = { constant = "ACTIVE" }          # the vehicle has no enable bit: not sent

    [messages.VEHICLE_STATUS.signals]
    DRIVE_MODE = { message = "VAR_VALUES", signal = "ENABLE_MOTORS", values = { MANNED = 0, UNMANNED = 1 } }
    ...

    [vehicle_messages.TORQUE_CMD]
    protection = { scheme = "comma_body", counter_signal = "COUNTER", checksum_signal = "CHECKSUM" }

A vehicle value is ``controller value × factor + offset``; ``factor`` defaults to the ratio of the two
units (the controller's from its DBC, the vehicle's from its DBC or ``unit`` here), so m/s onto km/h needs
no factor. ``values`` maps an enumerated controller signal's names onto the vehicle's values (default: the
vehicle's value table, by name). A ``constant`` stands for a signal the vehicle does not have: received,
the controller sees the constant; sent, nothing. ``[messages.X] to = "V"`` maps every signal of X not
listed onto the same-named signal of V (the built-in configuration is that for every message).

Each vehicle message the map uses names its end-to-end ``protection`` (can_dbc/protection.py) — there is
no default, a missing one is refused — and may give ``cycle_time_ms`` where its DBC has no
``GenMsgCycleTime``, and ``constants`` for the signals of a sent message the controller does not fill.
Everything is checked when the protocol is built (can_dbc/vehicle_protocol.py), before anything moves.
"""

from __future__ import annotations

from pathlib import Path
from typing import Union

from pydantic import Field

from can_dbc.protection import MessageProtection
from foundation.config import StrictModel, load_config

Value = Union[float, str]


class SignalRoute(StrictModel):
    """Where one controller signal lives on the vehicle (or the ``constant`` that stands for it)."""

    message: str | None = Field(None, description="the vehicle message (default: the controller message's `to`)")
    signal: str | None = Field(None, description="the vehicle signal (default: the controller signal's name)")
    factor: float | None = Field(None, description="vehicle units per controller unit (default: from the units)")
    offset: float = Field(0.0, description="vehicle value of a controller value of 0")
    unit: str | None = Field(None, description="the vehicle signal's unit where its DBC writes none")
    values: dict[str, float] | None = Field(
        None, description="enumerations: controller value name -> vehicle value (default: by name)")
    constant: Value | None = Field(None, description="no vehicle signal: received as this value, not sent")


class MessageRoute(StrictModel):
    """One controller message: the vehicle message(s) its signals come from or go to."""

    to: str | None = Field(None, description="the vehicle message of every signal not listed in `signals`")
    signals: dict[str, SignalRoute] = Field(default_factory=dict)
    trigger: str | None = Field(
        None, description="received: the vehicle message whose frame completes this message, the others' latest "
                          "fresh values joining it (default: the vehicle message of the first signal)")


class VehicleMessage(StrictModel):
    """One vehicle message the map uses: its protection, its cycle, the fixed values of its other signals."""

    protection: MessageProtection
    cycle_time_ms: int | None = Field(None, ge=1, le=60_000,
                                      description="where its DBC has no GenMsgCycleTime (received messages)")
    constants: dict[str, Value] = Field(default_factory=dict,
                                        description="sent messages: signals the controller does not fill")


class SignalMap(StrictModel):
    """The whole map (a TOML file): controller messages -> routes, vehicle messages -> their settings."""

    messages: dict[str, MessageRoute]
    vehicle_messages: dict[str, VehicleMessage] = Field(default_factory=dict)


def load_signal_map(path: str | Path) -> SignalMap:
    """Read and check the map's shape (unknown keys, types); ``ConfigError`` naming the file and the key."""
    return load_config(path, SignalMap)
