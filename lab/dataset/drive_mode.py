"""Who drove when: the DRIVE_MODE of VEHICLE_STATUS as the controller received it, over a run's time.

A dataset learns how a person drives, so it keeps only time the vehicle reported MANNED
(docs/prediction.md, "Manned-only samples"). The ECU sends VEHICLE_STATUS every 20 ms with DRIVE_MODE
MANNED, UNMANNED or ESTOP (can_dbc/values.py ``DriveMode``). The log holds it twice:

- ``/can/decoded/VEHICLE_STATUS``: every frame the controller's RX checks accepted (CRC, alive counter),
  decoded — read first;
- ``/can/rx``: every raw frame received — read only where a run has no decoded VEHICLE_STATUS, through
  the same checks (vehicle/can_io/rx_validator.py), so a frame the controller would reject says nothing.

A status holds from its stamp until the next one, at most 3 cycle times (60 ms: the receiver's own
timeout); time that no valid status covers is ``unknown`` — nobody can say who drove. ESTOP is not MANNED:
the e-stop overrides the driver and the tracks stop.

``ModeTimeline`` cuts a run's time into contiguous segments of one mode. A sample spanning [s, e] is kept
only if the span lies inside one MANNED stretch, shrunk by ``margin`` at each end where the stretch meets
another mode or unknown time (a mode change: a handover is not steady driving — the person reaching
for the switch, the vehicle slowing to a stop). The log's own start and end are no mode change, so a run
driven MANNED throughout loses nothing.
"""

from __future__ import annotations

import json
from dataclasses import dataclass

import numpy as np

from can_dbc.values import DriveMode

STATUS_MESSAGE = "VEHICLE_STATUS"
DECODED_STATUS = "/can/decoded/VEHICLE_STATUS"
RAW_RX = "/can/rx"
UNKNOWN = "unknown"
MODE_NAMES = tuple(m.name for m in DriveMode)  # MANNED, UNMANNED, ESTOP
HOLD_CYCLES = 3  # a status holds for at most this many cycle times (the RX validator's freshness)

# why a sample is not kept, in the order they are judged (the manifest's ``dropped`` keys)
UNMANNED_DROP, UNKNOWN_DROP, MARGIN_DROP = "unmanned", "mode_unknown", "mode_change_margin"


def mode_name(value) -> str:
    """The DriveMode name of a decoded DRIVE_MODE (a number, or the name as a log stores a choice);
    ``unknown`` for anything outside the DBC's table."""
    if isinstance(value, str):
        return value if value in MODE_NAMES else UNKNOWN
    try:
        f = float(value)
        return DriveMode(int(f)).name if f == int(f) else UNKNOWN
    except (TypeError, ValueError, OverflowError):
        return UNKNOWN


def decoded_status_mode(payload: bytes) -> tuple[int, str]:
    """(stamp_ns, mode name) of one /can/decoded/VEHICLE_STATUS record."""
    s = json.loads(payload)
    return int(s["stamp_ns"]), mode_name(s["signals"]["DRIVE_MODE"])


class RawStatusReader:
    """DRIVE_MODE from the raw /can/rx frames: each frame judged as the controller's receiver judges it, through
    the run's own protocol (``protocol``: rebuilt from the log's /config/can_protocol; None: the built-in)."""

    def __init__(self, protocol=None):
        from can_dbc.vehicle_protocol import builtin_protocol
        from vehicle.can_io.rx_validator import RxValidator

        self._rx = RxValidator(protocol if protocol is not None else builtin_protocol(), [STATUS_MESSAGE])
        self.stamps: list[int] = []
        self.modes: list[str] = []

    def add(self, payload: bytes) -> None:
        from vehicle.logging.can_channels import can_message_from_json

        record = json.loads(payload)
        stamp = int(record["stamp_ns"])
        result = self._rx.accept(can_message_from_json(record, stamp / 1e9), stamp)
        for name, signals in result.messages if result.ok else ():
            if name == STATUS_MESSAGE:
                self.stamps.append(stamp)
                self.modes.append(mode_name(signals["DRIVE_MODE"]))


def status_hold_ns(protocol=None) -> int:
    """How long a status holds: ``HOLD_CYCLES`` of VEHICLE_STATUS's cycle on the run's protocol (None: built-in)."""
    from can_dbc.vehicle_protocol import builtin_protocol

    return HOLD_CYCLES * (protocol if protocol is not None else builtin_protocol()).cycle_time_ns(STATUS_MESSAGE)


@dataclass(frozen=True)
class ModeTimeline:
    """Contiguous segments [start_ns[k], end_ns[k]) of one mode each (MODE_NAMES or ``unknown``), covering
    the run from its first to its last recorded instant."""

    start_ns: np.ndarray  # (K,) int64
    end_ns: np.ndarray  # (K,) int64
    mode: tuple[str, ...]

    @classmethod
    def from_status(cls, stamp_ns, modes, hold_ns: int, span_ns: tuple[int, int]) -> "ModeTimeline":
        """The timeline of status records (``stamp_ns``, ``modes``) over the run's ``span_ns`` (first, last
        instant recorded): each status holds until the next, at most ``hold_ns``; the rest is unknown."""
        t = np.asarray(stamp_ns, dtype=np.int64)
        order = np.argsort(t, kind="stable")
        t, m = t[order], [modes[k] for k in order]
        lo, hi = int(span_ns[0]), int(span_ns[1])
        if len(t):
            lo, hi = min(lo, int(t[0])), max(hi, int(t[-1]))
        end = hi + 1  # half-open segments: the run's last instant lies inside the last one
        segments: list[list] = []

        def add(a: int, b: int, mode: str) -> None:
            a, b = max(a, lo), min(b, end)
            if b <= a:
                return
            if segments and segments[-1][2] == mode and segments[-1][1] == a:
                segments[-1][1] = b
            else:
                segments.append([a, b, mode])

        if len(t):
            add(lo, int(t[0]), UNKNOWN)
            nxt = np.append(t[1:], end)
            held = np.minimum(nxt, t + hold_ns)
            for k in range(len(t)):
                add(int(t[k]), int(held[k]), m[k])
                add(int(held[k]), int(nxt[k]), UNKNOWN)
        else:
            add(lo, end, UNKNOWN)
        a = np.array([s[0] for s in segments], dtype=np.int64)
        b = np.array([s[1] for s in segments], dtype=np.int64)
        return cls(a, b, tuple(s[2] for s in segments))

    def seconds(self) -> dict[str, float]:
        """Seconds of each mode (MODE_NAMES and ``unknown``, zeros included)."""
        out = dict.fromkeys((*MODE_NAMES, UNKNOWN), 0.0)
        for a, b, mode in zip(self.start_ns, self.end_ns, self.mode):
            out[mode] += (int(b) - int(a)) / 1e9
        return {k: round(v, 3) for k, v in out.items()}

    def usable(self, margin_ns: int) -> list[tuple[int, int]]:
        """[a, b): the MANNED stretches without a margin at each end that meets another segment."""
        out = []
        last = len(self.mode) - 1
        for k, (a, b, mode) in enumerate(zip(self.start_ns, self.end_ns, self.mode)):
            if mode != DriveMode.MANNED.name:
                continue
            a = int(a) + (margin_ns if k > 0 else 0)
            b = int(b) - (margin_ns if k < last else 0)
            if b > a:
                out.append((a, b))
        return out

    def judge(self, span_lo_ns: np.ndarray, span_hi_ns: np.ndarray, margin_ns: int) -> np.ndarray:
        """Per span [lo, hi] (closed): "" kept, or why not — UNMANNED_DROP where it touches UNMANNED or
        ESTOP time, else UNKNOWN_DROP where it touches unknown time or lies outside the run, else
        MARGIN_DROP (it touches only MANNED time, but within a margin of a mode change)."""
        lo, hi = np.asarray(span_lo_ns, dtype=np.int64), np.asarray(span_hi_ns, dtype=np.int64)
        kept = np.zeros(len(lo), dtype=bool)
        for a, b in self.usable(margin_ns):
            kept |= (lo >= a) & (hi < b)
        touches_other = np.zeros(len(lo), dtype=bool)
        touches_unknown = (lo < self.start_ns[0]) | (hi >= self.end_ns[-1])
        for a, b, mode in zip(self.start_ns, self.end_ns, self.mode):
            if mode == DriveMode.MANNED.name:
                continue
            touches = (lo < b) & (hi >= a)
            if mode == UNKNOWN:
                touches_unknown |= touches
            else:
                touches_other |= touches
        why = np.where(touches_other, UNMANNED_DROP, np.where(touches_unknown, UNKNOWN_DROP, MARGIN_DROP))
        return np.where(kept, "", why)
