"""Frames through the signal map at run time: controller messages -> vehicle frames, vehicle frames -> controller
messages. Both hold one sender's or receiver's state; the ``VehicleProtocol`` they read is immutable.

``ProtocolEncoder.encode(name, signals)`` checks the controller's values against the controller's DBC,
converts each onto its vehicle signal (value × factor + offset, or the enumeration's vehicle value),
keeps them, and packs every vehicle message whose first feeding controller message this is — with the
values the other feeding messages left last and the message's constants; it returns the frames (a
controller message split over two vehicle messages gives two, its trigger's last, so a receiver completes
the message with this encode's parts). Counters and checksums are the packer's.

``ReceiveRouter.route(vehicle_message, signals, counter, now_ns)`` converts a validated vehicle frame back
and emits each controller message whose trigger it is; a controller message that also takes signals from
other vehicle messages joins their latest values only while those are fresh (their own timeout), so a
silent part makes the whole message stale. A vehicle value with no controller counterpart (an enumeration
value not in the map) or outside the controller's DBC range rejects the frame.
"""

from __future__ import annotations

import math
from collections import Counter
from collections.abc import Iterable, Mapping

import can

from can_dbc.packer import CanPacker, checked_value, message_specs
from can_dbc.protocol_model import ControllerMessage, VehicleProtocol
from can_dbc.signal_spec import SignalSpec


class ProtocolEncoder:
    """One sender's packer for ``protocol``. ``clip``: the simulator's vehicle — converted values are clamped
    into the vehicle signal's DBC range (as a sensor saturates) and a vehicle signal the map leaves unfilled is
    sent as the value of its range nearest 0 (its first value-table entry for an enumeration). The controller
    never clips: its gate keeps commands within limits, and a value outside the vehicle's range is a
    ``ValueError``. ``authenticator``: signs the vehicle messages it covers (can_dbc/secoc.py)."""

    def __init__(self, protocol: VehicleProtocol, clip: bool = False, authenticator=None) -> None:
        self.protocol = protocol
        self.packer = CanPacker(None, specs=protocol.vehicle_specs, authenticator=authenticator)
        self._controller = message_specs(protocol.controller_db, None)
        self._vehicle_payload = {v: {s.name: s for s in spec.payload} for v, spec in protocol.vehicle_specs.items()}
        self._clip = clip
        self._latched: dict[str, dict[str, float]] = {v: {} for v in protocol.vehicle_specs}
        self._first_feeder = {v: protocol.feeding(v)[0].name for v in protocol.vehicle_specs if protocol.feeding(v)}
        self._single_feeder = {v for v in protocol.vehicle_specs if len(protocol.feeding(v)) == 1}
        # per controller message, the vehicle messages it sends, the trigger's last: a receiver joins the other
        # parts it has just received (computed once: encode runs every 10 ms)
        self._send_order = {name: tuple(v for v in sorted(m.sources, key=lambda v, t=m.trigger: v == t)
                                        if self._first_feeder.get(v) == name)
                            for name, m in protocol.messages.items()}
        self.incomplete: Counter[str] = Counter()  # vehicle message -> encodes that lacked another feeder's values

    def encode(self, name: str, signals: Mapping[str, object], counter: int | None = None,
               timestamp_s: float | None = None) -> list[can.Message]:
        """The vehicle frames of controller message ``name``; ``ValueError`` naming a bad or unmapped value."""
        p = self.protocol
        m = p.messages.get(name)
        if m is None:
            raise ValueError(f"{name} is not mapped on this vehicle; mapped: {', '.join(p.messages)}")
        if p.identity:
            return [self.packer.pack(name, signals, counter=counter, timestamp_s=timestamp_s)]
        values = self._controller_values(name, signals)
        for lk in m.links:
            if lk.vehicle_signal is None:
                continue
            spec = self._vehicle_payload[lk.vehicle_message][lk.vehicle_signal]
            x = lk.vehicle_value(values[lk.controller_signal])
            if self._clip:
                x = min(max(x if math.isfinite(x) else 0.0, spec.minimum), spec.maximum)
            x = _on_grid(spec, x)
            self._latched[lk.vehicle_message][lk.vehicle_signal] = x
        frames = []
        for v in self._send_order[name]:
            payload = {**p.constants.get(v, {}), **self._latched[v]}
            if self._clip and len(payload) != len(p.vehicle_specs[v].payload):
                payload = {**{s.name: _rest_value(s) for s in p.vehicle_specs[v].payload}, **payload}
            if len(payload) != len(p.vehicle_specs[v].payload):
                self.incomplete[v] += 1
                continue
            frames.append(self.packer.pack(v, payload, counter=counter if v in self._single_feeder else None,
                                           timestamp_s=timestamp_s))
        return frames

    def _controller_values(self, name: str, signals: Mapping[str, object]) -> dict[str, float]:
        spec = self._controller[name]
        if not isinstance(signals, Mapping):
            raise ValueError(f"{name}: signals must be a mapping of signal name to value, got {type(signals).__name__}")
        unknown = set(signals) - spec.payload_names
        missing = spec.payload_names - set(signals)
        if unknown or missing:
            raise ValueError(f"{name}: " + (f"unknown signal(s) {', '.join(sorted(map(str, unknown)))}" if unknown else
                                            f"missing signal(s) {', '.join(sorted(missing))}"))
        return {s.name: float(checked_value(name, s, signals[s.name])) for s in spec.payload}


class ReceiveRouter:
    """One receiver's conversion of validated vehicle frames into the controller messages ``names``.
    ``timeout_ns``: vehicle message -> how old its latest values may be to join another's trigger."""

    def __init__(self, protocol: VehicleProtocol, names: Iterable[str], timeout_ns: Mapping[str, int]) -> None:
        self.protocol = protocol
        self.names = frozenset(names)
        self._timeout_ns = dict(timeout_ns)
        self._controller = {n: {s.name: s for s in spec.payload}
                            for n, spec in message_specs(protocol.controller_db, None).items()}
        self._feeding: dict[str, tuple[ControllerMessage, ...]] = {
            v: tuple(m for m in protocol.feeding(v) if m.name in self.names) for v in protocol.vehicle_specs}
        self._latched: dict[str, dict[str, tuple[float, int]]] = {n: {} for n in self.names}
        self.incomplete: Counter[str] = Counter()  # controller message -> triggers that lacked a fresh part

    @property
    def streams(self) -> frozenset[str]:
        """The vehicle messages that feed ``names``."""
        return frozenset(v for v, ms in self._feeding.items() if ms)

    def route(self, vehicle_message: str, signals: Mapping[str, float], counter: int | None,
              now_ns: int) -> tuple[tuple[str, dict], ...] | None:
        """The controller messages this frame completes, ((name, signals), ...); None: a value of the frame
        has no controller counterpart (the frame is rejected, nothing is kept)."""
        if self.protocol.identity:
            return ((vehicle_message, dict(signals)),) if vehicle_message in self.names else ()
        converted: list[tuple[str, str, float]] = []
        for m in self._feeding.get(vehicle_message, ()):
            spec = self._controller[m.name]
            for lk in m.links:
                if lk.vehicle_message != vehicle_message:
                    continue
                x = lk.controller_value(float(signals[lk.vehicle_signal]))
                if x is None or not _accepts(spec[lk.controller_signal], x):
                    return None
                converted.append((m.name, lk.controller_signal, x))
        for cname, sname, x in converted:
            self._latched[cname][sname] = (x, now_ns)
        out = []
        for m in self._feeding.get(vehicle_message, ()):
            if m.trigger != vehicle_message:
                continue
            assembled = self._assemble(m, now_ns)
            if assembled is None:
                self.incomplete[m.name] += 1
            else:
                out.append((m.name, assembled))
        return tuple(out)

    def _assemble(self, m: ControllerMessage, now_ns: int) -> dict | None:
        latched = self._latched[m.name]
        values = {}
        for lk in m.links:
            if lk.vehicle_signal is None:
                values[lk.controller_signal] = lk.constant
                continue
            entry = latched.get(lk.controller_signal)
            if entry is None:
                return None
            if lk.vehicle_message != m.trigger and not 0 <= now_ns - entry[1] <= self._timeout_ns[lk.vehicle_message]:
                return None
            values[lk.controller_signal] = entry[0]
        return values


def _on_grid(spec: SignalSpec, x: float) -> float:
    """``x`` on the vehicle signal's own grid (raw = round((x − offset) / scale)): what its bits can hold."""
    if not math.isfinite(x):
        return x
    scale, offset = float(spec.signal.scale), float(spec.signal.offset)
    raw = round((x - offset) / scale)
    return float(raw) if spec.is_integer else raw * scale + offset


def _rest_value(spec: SignalSpec) -> float:
    if spec.choices is not None:
        return float(min(spec.choices))
    return min(max(0.0, spec.minimum), spec.maximum)


def _accepts(spec: SignalSpec, x: float) -> bool:
    if spec.choices is not None:
        return float(x).is_integer() and int(x) in spec.choices
    slack = 1e-9 * max(1.0, abs(spec.minimum), abs(spec.maximum))
    return math.isfinite(x) and spec.minimum - slack <= x <= spec.maximum + slack
