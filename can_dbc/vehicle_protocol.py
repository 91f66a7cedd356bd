"""``VehicleProtocol``: the vehicle's DBC files and the signal map, checked together before anything moves.

Built from ``[can] dbc`` (one or more DBC files; ``"builtin"`` is the packaged tracked_vehicle.dbc) and
``[can] signal_map`` (can_dbc/signal_map.py). The built-in configuration — the packaged DBC and
can_dbc/maps/builtin.toml, the identity on every message — is one such protocol among others.

``build_protocol`` refuses, with a ``ProtocolError`` naming the message and signal, anything that does not
fit: a DBC that does not parse, two files defining one name or id, a controller message or signal the
controller does not know, an unmapped controller signal, a vehicle message or signal the DBC does not have,
a vehicle message without a named protection, a protection whose signals or bytes do not fit, a received
message without a cycle time, units that do not convert and no factor, a sent value range (the
controller's limits) outside the vehicle signal's DBC range, a received range that cannot show the
controller's limits, a resolution coarser than 1 % of a limit, an enumeration value without a counterpart,
a sent vehicle signal that nothing fills, a vehicle message that carries both directions.
"""

from __future__ import annotations

import functools
import tomllib
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from importlib import resources
from pathlib import Path

import cantools
from cantools.database.can import Database, Message

from can_dbc.database import load_database
from can_dbc.protocol_checks import ProtocolChecker
from can_dbc.protocol_model import ControllerMessage, Link, ProtocolError, VehicleProtocol
from can_dbc.signal_map import SignalMap, load_signal_map
from foundation.config import ConfigError, parse_config

__all__ = [
    "ControllerMessage",
    "Link",
    "ProtocolError",
    "VehicleProtocol",
    "build_protocol",
    "builtin_protocol",
    "controller_limits_from",
    "load_dbc_files",
    "load_protocol",
]

BUILTIN = "builtin"
BUILTIN_MAP = "builtin.toml"


@functools.cache
def builtin_protocol() -> VehicleProtocol:
    """The packaged DBC with can_dbc/maps/builtin.toml: the identity on every message (built once; the
    protocol is immutable, the packers and routers made from it hold the state)."""
    return build_protocol([BUILTIN], _builtin_map())


def load_protocol(dbc: Sequence[str | Path] | str | Path, signal_map: str | Path | SignalMap | None,
                  limits: Mapping[tuple[str, str], tuple[float, float]] | None = None) -> VehicleProtocol:
    """The protocol of ``[can] dbc`` and ``[can] signal_map`` (None: the built-in map, with the built-in DBC only)."""
    files = [dbc] if isinstance(dbc, (str, Path)) else list(dbc)
    if signal_map is None:
        if [str(f) for f in files] != [BUILTIN]:
            raise ProtocolError(f"[can] dbc = {[str(f) for f in files]} needs a [can] signal_map: the controller "
                                f"cannot guess which of the vehicle's signals carry its own")
        return builtin_protocol() if limits is None else build_protocol(files, _builtin_map(), limits)
    if not isinstance(signal_map, SignalMap):
        try:
            signal_map = load_signal_map(signal_map)
        except ConfigError as exc:
            raise ProtocolError(str(exc)) from None
    return build_protocol(files, signal_map, limits)


def _builtin_map() -> SignalMap:
    text = resources.files("can_dbc").joinpath("maps", BUILTIN_MAP).read_text(encoding="utf-8")
    return parse_config(tomllib.loads(text), SignalMap, source=f"can_dbc/maps/{BUILTIN_MAP}")


def load_dbc_files(files: Sequence[str | Path]) -> Database:
    """The vehicle's messages from every file (``"builtin"``: the packaged DBC). A file that does not parse,
    holds no message, or defines a name or id another file defines is refused. Public DBC collections hold
    messages cantools' strict checks refuse (overlapping signals of a signal group, say), so a file is read
    leniently and each message the signal map uses is checked strictly when the protocol is built."""
    if not files:
        raise ProtocolError("[can] dbc lists no DBC file")
    messages: list[Message] = []
    nodes, owner_of_name, owner_of_id = [], {}, {}
    for f in files:
        label = str(f) if not isinstance(f, DbcText) else f.label
        if isinstance(f, DbcText):
            try:
                db = cantools.database.load_string(f.text, database_format="dbc", strict=False)
            except Exception as exc:  # noqa: BLE001 - as for a file
                raise ProtocolError(f"[can] dbc: {label} (as recorded) is not a DBC cantools can read: {exc}") from None
        elif label == BUILTIN:
            db = load_database()
        else:
            path = Path(f)
            if not path.is_file():
                raise ProtocolError(f"[can] dbc: {label} is not a file")
            try:
                db = cantools.database.load_file(path, database_format="dbc", strict=False)
            except Exception as exc:  # noqa: BLE001 - cantools raises many kinds; each is a bad DBC named here
                text = str(exc).strip().splitlines()
                raise ProtocolError(f"[can] dbc: {label} is not a DBC cantools can read: "
                                    f"{text[0] if text else type(exc).__name__}") from None
        if not db.messages:
            raise ProtocolError(f"[can] dbc: {label} defines no message")
        for m in db.messages:
            key = (m.frame_id, bool(m.is_extended_frame))
            if m.name in owner_of_name:
                raise ProtocolError(f"[can] dbc: message {m.name} is defined in both {owner_of_name[m.name]} and {label}")
            if key in owner_of_id:
                raise ProtocolError(f"[can] dbc: id 0x{m.frame_id:X} is {owner_of_id[key]} and {m.name} ({label})")
            owner_of_name[m.name] = label
            owner_of_id[key] = f"{m.name} ({label})"
            messages.append(m)
        nodes.extend(n for n in db.nodes if n.name not in {x.name for x in nodes})
    return Database(messages=messages, nodes=nodes, buses=[], strict=False)


@dataclass(frozen=True)
class DbcText:
    """A DBC file's text as a run's log recorded it (/config/can_protocol), under its original name."""

    label: str
    text: str


def protocol_from_record(record: Mapping) -> VehicleProtocol:
    """The protocol a run used, rebuilt from its /config/can_protocol record (vehicle/runtime/log_records.py):
    the recorded DBC texts and signal map, without the vehicle's files; the same checks as at start, without
    the vehicle's limits (the run's own checks had them)."""
    if record.get("identity"):
        return builtin_protocol()
    files = [BUILTIN if d["file"] == BUILTIN else DbcText(d["file"], d["text"]) for d in record["dbc"]]
    try:
        signal_map = parse_config(dict(record["signal_map"]), SignalMap, source="the log's /config/can_protocol")
    except ConfigError as exc:
        raise ProtocolError(str(exc)) from None
    return build_protocol(files, signal_map)


def controller_limits_from(max_track_speed_mps: float) -> dict[tuple[str, str], tuple[float, float]]:
    """The ranges the controller sends and must be able to see, from the vehicle's limits: the track speed
    commands within ±max_track_speed, the measured track speeds at least that wide."""
    v = float(max_track_speed_mps)
    return {("TRACK_SPEED_CMD", "LEFT_SPEED_CMD"): (-v, v), ("TRACK_SPEED_CMD", "RIGHT_SPEED_CMD"): (-v, v),
            ("VEHICLE_STATUS", "LEFT_SPEED_MEAS"): (-v, v), ("VEHICLE_STATUS", "RIGHT_SPEED_MEAS"): (-v, v)}


def build_protocol(files: Sequence[str | Path], signal_map: SignalMap,
                   limits: Mapping[tuple[str, str], tuple[float, float]] | None = None) -> VehicleProtocol:
    """Check ``signal_map`` against the controller's DBC and the vehicle's ``files``; ``ProtocolError`` on
    the first thing that does not fit. ``limits``: (controller message, signal) -> the range the
    controller sends (sent signals) or must see (received signals); default: the controller DBC's range."""
    controller_db = load_database()
    vehicle_db = load_dbc_files(files)
    return ProtocolChecker(controller_db, vehicle_db, signal_map, dict(limits or {}),
                           tuple(f.label if isinstance(f, DbcText) else str(f) for f in files)).build()


def as_protocol(protocol_or_db: VehicleProtocol | Database) -> VehicleProtocol:
    """``protocol_or_db`` itself, or the built-in protocol for the built-in DBC's ``Database`` (tools and tests
    that speak the built-in protocol pass the DBC they loaded); another DBC without a signal map is refused."""
    if isinstance(protocol_or_db, VehicleProtocol):
        return protocol_or_db
    builtin = builtin_protocol()
    names = {m.name for m in getattr(protocol_or_db, "messages", ())}
    if names != {m.name for m in builtin.vehicle_db.messages}:
        raise ProtocolError("a DBC other than the built-in one needs a signal map (can_dbc/vehicle_protocol.py "
                            "load_protocol)")
    return builtin
