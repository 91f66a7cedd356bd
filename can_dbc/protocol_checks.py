"""``ProtocolChecker``: every check of a signal map against the controller's DBC and the vehicle's, at start.

Each failure is a ``ProtocolError`` that names the controller message and signal, the vehicle message and
signal, and what to change (can_dbc/vehicle_protocol.py lists them). Ranges are compared in the
controller's units: the vehicle signal's DBC range converted back through factor and offset.
"""

from __future__ import annotations

import difflib
import math
from collections.abc import Mapping

from cantools.database.can import Database

from can_dbc.packer import BUILTIN_PROTECTIONS, checked_value, message_specs
from can_dbc.protected_layout import protected_layout
from can_dbc.protection import MessageProtection
from can_dbc.protocol_model import CONTROLLER_NODE, ControllerMessage, Link, ProtocolError, VehicleProtocol
from can_dbc.signal_map import SignalMap, SignalRoute
from can_dbc.signal_spec import MessageSpec, SignalSpec, message_spec
from can_dbc.units import factor_between, is_known, normalise

RESOLUTION_SHARE = 0.01  # one LSB of a limited signal may be at most 1 % of its limit
RANGE_SLACK = 1e-9  # relative: DBC bounds are decimal text
NS_PER_MS = 1_000_000
BUILTIN_PROTECTION = MessageProtection()


class ProtocolChecker:
    def __init__(self, controller_db: Database, vehicle_db: Database, signal_map: SignalMap,
                 limits: Mapping[tuple[str, str], tuple[float, float]], sources: tuple[str, ...]) -> None:
        self.controller_db, self.vehicle_db, self.map, self.limits = controller_db, vehicle_db, signal_map, limits
        self.sources = sources
        self.controller = message_specs(controller_db, None)
        self.vehicle_messages = {m.name: m for m in vehicle_db.messages}
        self.specs: dict[str, MessageSpec] = {}

    def build(self) -> VehicleProtocol:
        used = self._used_vehicle_messages()
        protections = self._protections(used)
        mapped = {name: self._controller_message(name) for name in self.map.messages}
        self._directions(mapped)
        constants = self._sent_constants(mapped)
        cycles = self._cycles(mapped)
        identity = all(v.protection == BUILTIN_PROTECTIONS.get(name, BUILTIN_PROTECTION)
                       for name, v in self.map.vehicle_messages.items()) and all(
            lk.identity and lk.vehicle_message == m.name and lk.vehicle_signal == lk.controller_signal
            for m in mapped.values() for lk in m.links)
        return VehicleProtocol(self.controller_db, self.vehicle_db, mapped, protections, constants, cycles,
                               self.sources, identity, dict(self.specs), self.map.model_dump(mode="json"))

    # -- vehicle messages -------------------------------------------------------------------------------
    def _used_vehicle_messages(self) -> list[str]:
        used: dict[str, None] = {}
        for cname, route in self.map.messages.items():
            if cname not in self.controller:
                raise ProtocolError(f"signal map [messages.{cname}]: not a controller message; they are "
                                    f"{', '.join(self.controller)}")
            names = [route.to] + [r.message for r in route.signals.values()]
            for v in names:
                if v is not None:
                    self._vehicle_message(v, f"[messages.{cname}]")
                    used[v] = None
        return list(used)

    def _vehicle_message(self, name: str, where: str):
        m = self.vehicle_messages.get(name)
        if m is None:
            close = difflib.get_close_matches(name, self.vehicle_messages, n=3)
            hint = f"; did you mean {', '.join(close)}?" if close else ""
            raise ProtocolError(f"signal map {where}: vehicle message {name!r} is not in [can] dbc "
                                f"({', '.join(self.sources)}){hint}")
        return m

    def _protections(self, used: list[str]) -> dict[str, MessageProtection]:
        extra = sorted(set(self.map.vehicle_messages) - set(used))
        if extra:
            raise ProtocolError(f"signal map [vehicle_messages.{extra[0]}]: no mapped signal uses this message")
        out = {}
        for v in used:
            settings = self.map.vehicle_messages.get(v)
            if settings is None:
                raise ProtocolError(f"signal map: vehicle message {v} has no [vehicle_messages.{v}] protection; name "
                                    f"its scheme (none, counter, crc8_sae_j1850, crc8_autosar, comma_body, toyota, honda)")
            m = self.vehicle_messages[v]
            try:
                m.refresh(strict=True)  # overlapping signals, signals past the frame: cantools' strict checks
            except Exception as exc:  # noqa: BLE001 - cantools' errors name the signals
                raise ProtocolError(f"[can] dbc ({', '.join(self.sources)}): vehicle message {v}: "
                                    f"{str(exc).strip() or type(exc).__name__}") from None
            try:
                layout = protected_layout(m, settings.protection)
                self.specs[v] = message_spec(m, layout)
            except ValueError as exc:
                raise ProtocolError(f"signal map [vehicle_messages.{v}] protection: {exc}") from None
            out[v] = settings.protection
        return out

    # -- links --------------------------------------------------------------------------------------------
    def _controller_message(self, cname: str) -> ControllerMessage:
        route = self.map.messages[cname]
        cspec = self.controller[cname]
        sent = CONTROLLER_NODE in self.controller_db.get_message_by_name(cname).senders
        unknown = sorted(set(route.signals) - cspec.payload_names)
        if unknown:
            raise ProtocolError(f"signal map [messages.{cname}.signals]: {unknown[0]} is not a signal of {cname}; "
                                f"its signals are {', '.join(s.name for s in cspec.payload)}")
        by_name = {s.name: s for s in cspec.payload}
        order = list(route.signals) + [s.name for s in cspec.payload if s.name not in route.signals]
        links = []
        for sname in order:
            r = route.signals.get(sname)
            if r is None:
                if route.to is None:
                    raise ProtocolError(f"signal map: {cname}.{sname} is not mapped; give it a vehicle signal, a "
                                        f"constant, or [messages.{cname}] to = the vehicle message that carries it")
                r = SignalRoute(message=route.to)
            links.append(self._link(cname, by_name[sname], r, route.to, sent))
        sources = list(dict.fromkeys(lk.vehicle_message for lk in links if lk.vehicle_message is not None))
        trigger = route.trigger if route.trigger is not None else (sources[0] if sources else None)
        if trigger is not None and trigger not in sources:
            raise ProtocolError(f"signal map [messages.{cname}] trigger = {trigger!r}: none of {cname}'s signals is "
                                f"in it; its vehicle messages are {', '.join(sources) or 'none'}")
        return ControllerMessage(cname, tuple(links), trigger, sent)

    def _link(self, cname: str, c: SignalSpec, r: SignalRoute, default_message: str | None, sent: bool) -> Link:
        where = f"{cname}.{c.name}"
        if r.constant is not None:
            if r.message is not None or r.signal is not None or r.factor is not None or r.values is not None:
                raise ProtocolError(f"signal map: {where} gives a constant and a vehicle signal; give one")
            return Link(cname, c.name, None, None, constant=_controller_constant(where, c, r.constant))
        vname = r.message or default_message
        if vname is None:
            raise ProtocolError(f"signal map: {where} names no vehicle message (message = ..., or the message's `to`)")
        vspec = self.specs[vname]
        vsig_name = r.signal or c.name
        layout = vspec.layout
        if vsig_name in layout.e2e_names:
            raise ProtocolError(f"signal map: {where} -> {vname}.{vsig_name}: that signal is the message's "
                                f"{'counter' if layout.counter and layout.counter.name == vsig_name else 'checksum'}")
        vsigs = {s.name: s for s in vspec.payload}
        v = vsigs.get(vsig_name)
        if v is None:
            close = difflib.get_close_matches(vsig_name, vsigs, n=3)
            raise ProtocolError(f"signal map: {where} -> {vname}.{vsig_name}: {vname} has no signal {vsig_name!r}"
                                + (f"; did you mean {', '.join(close)}?" if close else
                                   f"; its signals are {', '.join(vsigs)}"))
        target = f"{vname}.{vsig_name}"
        if c.choices is not None:
            return self._enum_link(cname, c, r, vname, v, sent, where, target)
        if r.values is not None:
            raise ProtocolError(f"signal map: {where}: values are for enumerated signals; {c.name} is a number "
                                f"({c.describe_range()})")
        factor = self._factor(c, v, r, where, target)
        offset = float(r.offset)
        lo, hi = sorted(((v.minimum - offset) / factor, (v.maximum - offset) / factor))
        need = self.limits.get((cname, c.name))
        if sent:
            want = need if need is not None else (c.minimum, c.maximum)
            if not _within(want, (lo, hi)):
                raise ProtocolError(
                    f"signal map: the controller sends {where} in [{want[0]:g}, {want[1]:g}] {c.unit}".rstrip()
                    + f", which is [{_g(want[0] * factor + offset)}, {_g(want[1] * factor + offset)}] on {target}, "
                    f"outside its DBC range {v.describe_range()}")
        elif need is not None and not _within(need, (lo, hi)):
            raise ProtocolError(f"signal map: {target} shows {where} only within [{_g(lo)}, {_g(hi)}] {c.unit}; the "
                                f"controller must see [{need[0]:g}, {need[1]:g}] {c.unit}".rstrip())
        if need is not None:
            lsb = abs(float(v.signal.scale) / factor)
            limit = max(abs(need[0]), abs(need[1]))
            if lsb > RESOLUTION_SHARE * limit:
                raise ProtocolError(f"signal map: {target} resolves {where} to {lsb:g} {c.unit}, coarser than 1 % of "
                                    f"its limit {limit:g} {c.unit}")
        return Link(cname, c.name, vname, vsig_name, factor=factor, offset=offset)

    def _factor(self, c: SignalSpec, v: SignalSpec, r: SignalRoute, where: str, target: str) -> float:
        dbc_unit = v.unit.strip()
        if r.unit is not None and dbc_unit and normalise(r.unit) != normalise(dbc_unit):
            raise ProtocolError(f"signal map: {where} -> {target}: unit = {r.unit!r}, but the DBC says {dbc_unit!r}")
        vunit = dbc_unit or (r.unit or "")
        derived = factor_between(c.unit, vunit) if (vunit or not c.unit) else None
        if not c.unit and not vunit:
            derived = 1.0
        if r.factor is not None:
            f = float(r.factor)
            if not math.isfinite(f) or f == 0.0:
                raise ProtocolError(f"signal map: {where} -> {target}: factor {r.factor!r} must be finite and non-zero")
            if derived is not None and is_known(vunit) and is_known(c.unit) and not math.isclose(f, derived, rel_tol=1e-6):
                raise ProtocolError(f"signal map: {where} -> {target}: factor {f:g} contradicts the units "
                                    f"({c.unit} -> {vunit} is {derived:g}); drop the factor or fix the unit")
            return f
        if derived is None:
            raise ProtocolError(
                f"signal map: {where} ({c.unit or 'no unit'}) -> {target} ({vunit or 'no unit'}): the units do not "
                f"convert; give factor = the vehicle's units per {c.unit or 'controller unit'}")
        return derived

    def _enum_link(self, cname, c: SignalSpec, r: SignalRoute, vname, v: SignalSpec, sent, where, target) -> Link:
        if r.factor is not None or r.offset:
            raise ProtocolError(f"signal map: {where} is enumerated ({c.describe_range()}): map it with values, "
                                f"not factor/offset")
        labels = {label: number for number, label in c.choices.items()}
        if r.values is not None:
            bad = sorted(set(r.values) - set(labels))
            if bad:
                raise ProtocolError(f"signal map: {where} values: {bad[0]!r} is not a value of {c.name} "
                                    f"({', '.join(labels)})")
            to_vehicle = {labels[k]: float(x) for k, x in r.values.items()}
        elif v.choices is not None:
            vlabels = {label: number for number, label in v.choices.items()}
            to_vehicle = {labels[k]: float(vlabels[k]) for k in labels if k in vlabels}
        else:
            to_vehicle = {n: float(n) for n in c.choices}
        for number, x in to_vehicle.items():
            ok = (int(x) in v.choices) if v.choices is not None and float(x).is_integer() else (
                v.choices is None and v.minimum <= x <= v.maximum)
            if not ok:
                raise ProtocolError(f"signal map: {where} {c.choices[number]} -> {target} = {x:g}, which is not "
                                    f"{v.describe_range()}")
        if sent:
            missing = [c.choices[n] for n in sorted(c.choices) if n not in to_vehicle]
            if missing:
                raise ProtocolError(f"signal map: the controller sends {where} = {missing[0]}, which has no value on "
                                    f"{target}; add it to values")
        else:
            seen: dict[float, int] = {}
            for number, x in to_vehicle.items():
                if x in seen:
                    raise ProtocolError(f"signal map: {target} = {x:g} would read as both {c.choices[seen[x]]} and "
                                        f"{c.choices[number]} of {where}")
                seen[x] = number
        identity = all(float(n) == x for n, x in to_vehicle.items()) and len(to_vehicle) == len(c.choices)
        to_controller = {x: n for n, x in to_vehicle.items()}
        if identity:
            return Link(cname, c.name, vname, v.name)
        return Link(cname, c.name, vname, v.name, to_vehicle=to_vehicle, to_controller=to_controller)

    # -- whole messages -------------------------------------------------------------------------------------
    def _directions(self, mapped: dict[str, ControllerMessage]) -> None:
        direction: dict[str, tuple[bool, str]] = {}
        for m in mapped.values():
            for v in m.sources:
                if v in direction and direction[v][0] != m.sent:
                    other = direction[v][1]
                    sent, received = (m.name, other) if m.sent else (other, m.name)
                    raise ProtocolError(f"signal map: vehicle message {v} carries both what the controller sends "
                                        f"({sent}) and what it receives ({received})")
                direction[v] = (m.sent, m.name)

    def _sent_constants(self, mapped: dict[str, ControllerMessage]) -> dict[str, dict]:
        filled: dict[str, dict[str, str]] = {}
        for m in mapped.values():
            for lk in m.links:
                if lk.vehicle_message is None:
                    continue
                owners = filled.setdefault(lk.vehicle_message, {})
                if m.sent and lk.vehicle_signal in owners:
                    raise ProtocolError(f"signal map: {lk.vehicle_message}.{lk.vehicle_signal} is sent from both "
                                        f"{owners[lk.vehicle_signal]} and {m.name}.{lk.controller_signal}")
                owners[lk.vehicle_signal] = f"{m.name}.{lk.controller_signal}"
        out: dict[str, dict] = {}
        sent_vehicle = {v for m in mapped.values() if m.sent for v in m.sources}
        for v, settings in self.map.vehicle_messages.items():
            spec = self.specs[v]
            names = {s.name: s for s in spec.payload}
            for sig, value in settings.constants.items():
                if sig not in names:
                    raise ProtocolError(f"signal map [vehicle_messages.{v}] constants: {v} has no payload signal "
                                        f"{sig!r}; its signals are {', '.join(names)}")
                if sig in filled.get(v, {}):
                    raise ProtocolError(f"signal map [vehicle_messages.{v}] constants: {sig} is already mapped from "
                                        f"{filled[v][sig]}")
                try:
                    checked_value(v, names[sig], value)
                except ValueError as exc:
                    raise ProtocolError(f"signal map [vehicle_messages.{v}] constants: {exc}") from None
            if v in sent_vehicle:
                missing = [s for s in names if s not in filled.get(v, {}) and s not in settings.constants]
                if missing:
                    raise ProtocolError(f"signal map: the controller sends {v}, but nothing fills {v}.{missing[0]}; "
                                        f"map a controller signal onto it or give [vehicle_messages.{v}] constants")
            elif settings.constants:
                raise ProtocolError(f"signal map [vehicle_messages.{v}] constants: {v} is received, not sent")
            out[v] = dict(settings.constants)
        return out

    def _cycles(self, mapped: dict[str, ControllerMessage]) -> dict[str, int]:
        out = {}
        received = {v for m in mapped.values() if not m.sent for v in m.sources}
        for v, settings in self.map.vehicle_messages.items():
            ms = settings.cycle_time_ms or self.vehicle_messages[v].cycle_time
            if ms:
                out[v] = int(ms) * NS_PER_MS
            elif v in received:
                raise ProtocolError(f"signal map: {v} is received but has no cycle time (no GenMsgCycleTime in its "
                                    f"DBC): give [vehicle_messages.{v}] cycle_time_ms, which sets its timeout")
        return out


def _controller_constant(where: str, c: SignalSpec, value) -> float:
    if c.choices is not None:
        for number, label in c.choices.items():
            if value == label or (not isinstance(value, str) and float(value) == number):
                return float(number)
        raise ProtocolError(f"signal map: {where} constant {value!r} is not {c.describe_range()}")
    if isinstance(value, str) or not math.isfinite(float(value)) or not c.minimum <= float(value) <= c.maximum:
        raise ProtocolError(f"signal map: {where} constant {value!r} is not a number in {c.describe_range()}")
    return float(value)


def _within(inner: tuple[float, float], outer: tuple[float, float]) -> bool:
    slack = RANGE_SLACK * max(1.0, abs(outer[0]), abs(outer[1]))
    return outer[0] - slack <= min(inner) and max(inner) <= outer[1] + slack


def _g(x: float) -> str:
    return f"{x:.6g}"
