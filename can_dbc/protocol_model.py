"""The checked protocol's data: the links between controller and vehicle signals, per message and as a whole.

``VehicleProtocol`` is immutable: built once at start (can_dbc/vehicle_protocol.py checks it), shared by the
packers and routers (can_dbc/signal_routes.py) that hold the per-sender state.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass, field

from cantools.database.can import Database

from can_dbc.protection import MessageProtection
from can_dbc.signal_spec import MessageSpec

CONTROLLER_NODE = "CONTROLLER"


class ProtocolError(ValueError):
    """The vehicle's DBC and signal map do not fit the controller; the message names what and where."""


@dataclass(frozen=True)
class Link:
    """One controller signal and the vehicle signal that carries it (``vehicle_signal`` None: a constant)."""

    controller_message: str
    controller_signal: str
    vehicle_message: str | None
    vehicle_signal: str | None
    factor: float = 1.0
    offset: float = 0.0
    to_vehicle: Mapping[int, float] | None = None  # enumerations: controller value -> vehicle value
    to_controller: Mapping[float, int] | None = None
    constant: float | None = None

    @property
    def identity(self) -> bool:
        return self.factor == 1.0 and self.offset == 0.0 and self.to_vehicle is None

    def vehicle_value(self, value: float) -> float:
        if self.to_vehicle is not None:
            x = self.to_vehicle.get(int(value))
            if x is None:
                raise ValueError(f"{self.controller_message}.{self.controller_signal} = {value:g} has no value on "
                                 f"{self.vehicle_message}.{self.vehicle_signal}")
            return x
        return value * self.factor + self.offset

    def can_send(self, value: float) -> bool:
        """Whether the controller value ``value`` has a vehicle value (always, for a number)."""
        return self.to_vehicle is None or int(value) in self.to_vehicle

    def controller_value(self, value: float) -> float | None:
        """The controller's value of a received vehicle value; None for an enumeration value it has no name for."""
        if self.to_controller is not None:
            return self.to_controller.get(value)
        return (value - self.offset) / self.factor


@dataclass(frozen=True)
class ControllerMessage:
    """A mapped controller message: its links (in the map's order), its trigger, its direction."""

    name: str
    links: tuple[Link, ...]
    trigger: str | None  # the vehicle message that completes it when received (None: constants only)
    sent: bool  # the controller sends it (TRACK_SPEED_CMD, CONTROLLER_HEARTBEAT)

    @property
    def sources(self) -> tuple[str, ...]:
        return tuple(dict.fromkeys(lk.vehicle_message for lk in self.links if lk.vehicle_message is not None))


@dataclass(frozen=True)
class VehicleProtocol:
    """The checked protocol: the controller's DBC, the vehicle's, the links, protections and cycle times."""

    controller_db: Database
    vehicle_db: Database
    messages: Mapping[str, ControllerMessage]  # controller message -> its mapping
    protections: Mapping[str, MessageProtection]  # vehicle message -> protection
    constants: Mapping[str, Mapping[str, float | str]]  # vehicle message -> fixed signal values when sent
    cycle_ns: Mapping[str, int]  # vehicle message -> cycle time
    sources: tuple[str, ...] = ()  # the DBC files, for logs and the start summary
    identity: bool = False  # every link the identity onto the same-named message (the built-in protocol)
    vehicle_specs: Mapping[str, MessageSpec] = field(default_factory=dict)
    signal_map: Mapping = field(default_factory=dict)  # the map as read (JSON-able), for the run's log

    @property
    def provides(self) -> frozenset[str]:
        return frozenset(self.messages)

    def cycle_time_ns(self, controller_message: str) -> int:
        """The cycle of ``controller_message`` on this vehicle: its trigger's (received); the vehicle message's,
        else the controller's own cycle for it (sent: the controller sends at its rate)."""
        m = self._message(controller_message)
        vehicle = m.trigger or (m.sources[0] if m.sources else None)
        if vehicle is not None and vehicle in self.cycle_ns:
            return self.cycle_ns[vehicle]
        own = self.controller_db.get_message_by_name(controller_message).cycle_time
        if m.sent and own:
            return int(own) * 1_000_000
        raise ProtocolError(f"{controller_message} has no cycle time on this vehicle")

    def feeding(self, vehicle_message: str) -> tuple[ControllerMessage, ...]:
        """The controller messages with a signal in ``vehicle_message``, in map order."""
        return tuple(m for m in self.messages.values() if vehicle_message in m.sources)

    def sent_frames(self) -> frozenset[tuple[int, bool]]:
        """(id, extended) of the vehicle messages the controller sends: the transmitter's allow-list."""
        out = set()
        for m in self.messages.values():
            if m.sent:
                for v in m.sources:
                    msg = self.vehicle_db.get_message_by_name(v)
                    out.add((msg.frame_id, bool(msg.is_extended_frame)))
        return frozenset(out)

    def received_frames(self) -> frozenset[tuple[int, bool]]:
        """(id, extended) of the vehicle messages the controller reads: its receive filters."""
        out = set()
        for m in self.messages.values():
            if not m.sent:
                for v in m.sources:
                    msg = self.vehicle_db.get_message_by_name(v)
                    out.add((msg.frame_id, bool(msg.is_extended_frame)))
        return frozenset(out)

    def describe(self) -> list[str]:
        """One line per mapped controller message, for the start summary and the log."""
        lines = []
        for m in self.messages.values():
            parts = []
            for lk in m.links:
                if lk.vehicle_signal is None:
                    parts.append(f"{lk.controller_signal}={lk.constant:g} (constant)")
                elif lk.identity and lk.controller_signal == lk.vehicle_signal and lk.vehicle_message == m.name:
                    continue
                else:
                    conv = "" if lk.identity else (" (values)" if lk.to_vehicle else f" ×{lk.factor:g}"
                                                   + (f" {lk.offset:+g}" if lk.offset else ""))
                    parts.append(f"{lk.controller_signal}->{lk.vehicle_message}.{lk.vehicle_signal}{conv}")
            where = ", ".join(m.sources) or "constants"
            arrow = "->" if m.sent else "<-"
            lines.append(f"{m.name} {arrow} {where}" + (f": {'; '.join(parts)}" if parts else ""))
        return lines

    def _message(self, name: str) -> ControllerMessage:
        m = self.messages.get(name)
        if m is None:
            raise ProtocolError(f"{name} is not mapped on this vehicle; mapped: {', '.join(self.messages)}")
        return m
