"""Load the packaged tracked-vehicle DBC and read its timing attributes.

The DBC file (``can_dbc/tracked_vehicle.dbc``) is the single source of truth for ids, signal
layouts, value tables and cycle times (docs/can_protocol.md); code derives from it, never repeats it.
"""

from __future__ import annotations

from importlib import resources

import cantools
from cantools.database.can import Database

DBC_FILE_NAME = "tracked_vehicle.dbc"
NS_PER_MS = 1_000_000


def load_database() -> Database:
    """Parse the packaged DBC with cantools' strict checks (overlapping signals, signals past the DLC).

    A fresh ``Database`` is returned on every call (cantools databases are mutable); load it once
    at start-up and inject it.
    """
    text = resources.files("can_dbc").joinpath(DBC_FILE_NAME).read_text(encoding="utf-8")
    return cantools.database.load_string(text, database_format="dbc", strict=True)


def cycle_time_ns(db: Database, name: str) -> int:
    """The ``GenMsgCycleTime`` of message ``name`` in integer nanoseconds.

    Raises ``KeyError`` naming the known messages for an unknown name, ``ValueError`` when the
    message has no cycle time (an event message; none in this protocol).
    """
    try:
        message = db.get_message_by_name(name)
    except KeyError:
        known = ", ".join(sorted(m.name for m in db.messages))
        raise KeyError(f"unknown CAN message {name!r}; known: {known}") from None
    if not message.cycle_time:
        raise ValueError(f"CAN message {name!r} has no GenMsgCycleTime in the DBC")
    return int(message.cycle_time) * NS_PER_MS


def bus_baudrate_bps(db: Database) -> int:
    """The bus speed from the DBC's ``Baudrate`` attribute (500 000 for this protocol)."""
    if not db.buses or db.buses[0].baudrate is None:
        raise ValueError("the DBC defines no Baudrate attribute")
    return int(db.buses[0].baudrate)
