"""A runtime log's speeds and safety state over time, as a picture (`offroad log info FILE --plot OUT.png`).

The series are read linearly with foundation/mcap/log_scan.py, so a killed writer's log (no summary, cut
short) plots as a closed one, up to its last complete record:

- commanded track speeds: every TRACK_SPEED_CMD the controller sent on /can/tx, LEFT/RIGHT_SPEED_CMD and
  whether ENABLE was set;
- measured track speeds: every VEHICLE_STATUS the controller received on /can/rx, LEFT/RIGHT_SPEED_MEAS.

Both are read in the run's own vehicle protocol, the one the log records on /config/can_protocol (a vehicle's
DBC through its signal map, can_dbc/vehicle_protocol.py; a log without that record is read in the built-in
DBC). Each frame is judged as the receiving node judges it (vehicle/can_io/rx_validator.py: id, length,
checksum, counter, ranges): the log keeps received frames before their check, so a rejected one is not
plotted;
- the safety gate's state: /safety/state's ``state_code`` every cycle (DISENGAGED 0, ENGAGED 1, SOFT_STOP 2,
  ESTOP 3: vehicle/safety), named on the axis by the ``state`` names the log holds.

Times are log seconds from the log's first message. ``log_series`` returns the series (so they can be
checked against the frames), ``plot_log_series`` draws them.
"""

from __future__ import annotations

import json
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from can_dbc.vehicle_protocol import ProtocolError, builtin_protocol, protocol_from_record
from foundation.mcap.log_scan import NS_PER_S, LogScan, scan_log
from foundation.output_file import save_figure
from vehicle.can_io.rx_validator import RxValidator
from vehicle.logging.can_channels import can_message_from_json

CAN_RX, CAN_TX, SAFETY_STATE, PROTOCOL = "/can/rx", "/can/tx", "/safety/state", "/config/can_protocol"
COMMAND, STATUS = "TRACK_SPEED_CMD", "VEHICLE_STATUS"


@dataclass
class TrackSpeeds:
    """Left and right track speeds (m/s) at log times ``t_s``."""

    t_s: np.ndarray
    left_mps: np.ndarray
    right_mps: np.ndarray


@dataclass
class LogSeries:
    """What the plot draws, read from one log."""

    path: Path
    start_ns: int
    commanded: TrackSpeeds
    command_enabled: np.ndarray  # (n,) bool: the command frame's ENABLE
    measured: TrackSpeeds
    safety_t_s: np.ndarray
    safety_code: np.ndarray
    safety_names: dict[int, str] = field(default_factory=dict)  # state code -> the name the log gave it
    scan: LogScan | None = None


def log_series(path: str | Path) -> LogSeries:
    """The commanded and measured track speeds and the safety state of the log at ``path``, its frames read in
    the vehicle protocol it records; ValueError naming the file where it holds none of them, or where its
    recorded protocol does not build."""
    path = Path(path)
    cmd, meas, safety, names = [], [], [], {}
    frames = _FrameReader(path)

    def take(channel, message) -> None:
        try:
            record = json.loads(message.data)
        except ValueError:
            raise ValueError(f"{path}: a {channel.topic} message is not JSON") from None
        if channel.topic == PROTOCOL:
            frames.use(record)
        elif channel.topic == SAFETY_STATE:
            if "state_code" not in record:
                raise ValueError(f"{path}: its {SAFETY_STATE} records carry no state_code (a log older than the "
                                 f"plot); nothing plotted")
            safety.append((message.log_time, int(record["state_code"])))
            names[int(record["state_code"])] = str(record["state"])
        else:
            frames.add(channel.topic, message.log_time, record)

    scan = scan_log(path, on_message=take, topics=(CAN_RX, CAN_TX, SAFETY_STATE, PROTOCOL))
    frames.finish()
    for topic, t_ns, name, s in frames.decoded:
        if topic == CAN_TX and name == COMMAND:
            cmd.append((t_ns, s["LEFT_SPEED_CMD"], s["RIGHT_SPEED_CMD"], bool(s["ENABLE"])))
        elif topic == CAN_RX and name == STATUS:
            meas.append((t_ns, s["LEFT_SPEED_MEAS"], s["RIGHT_SPEED_MEAS"]))
    if not cmd and not meas and not safety:
        raise ValueError(f"{path}: no track speed commands ({CAN_TX} {COMMAND}), measurements ({CAN_RX} {STATUS}) "
                         f"or safety state ({SAFETY_STATE}) to plot")
    start = scan.start_ns or 0

    def times(rows) -> np.ndarray:
        return (np.array([r[0] for r in rows], dtype=np.int64) - start) / NS_PER_S

    def speeds(rows) -> TrackSpeeds:
        return TrackSpeeds(times(rows), np.array([r[1] for r in rows], dtype=np.float64),
                           np.array([r[2] for r in rows], dtype=np.float64))

    return LogSeries(path, start, speeds(cmd), np.array([r[3] for r in cmd], dtype=bool), speeds(meas),
                     times(safety), np.array([r[1] for r in safety], dtype=np.int64), names, scan)


class _FrameReader:
    """The CAN frames of one log, decoded into the controller's messages in the log's own protocol. Frames read
    before the protocol's record are held until it arrives (it is written at the start, so normally none are);
    a log that records none is read in the built-in DBC when the scan ends."""

    def __init__(self, path: Path) -> None:
        self.path = path
        self._validators: dict[str, RxValidator] | None = None
        self._held: list[tuple[str, int, dict]] = []
        self.decoded: list[tuple[str, int, str, dict]] = []  # (topic, log time ns, controller message, signals)

    def use(self, record: dict) -> None:
        """The protocol of the log's /config/can_protocol ``record`` (the first one counts)."""
        if self._validators is not None:
            return
        try:
            protocol = protocol_from_record(record)
        except (ProtocolError, KeyError, TypeError, ValueError) as exc:
            raise ValueError(f"{self.path}: channel {PROTOCOL}: the recorded CAN protocol does not build "
                             f"({exc}); nothing plotted") from exc
        self._start(protocol)

    def add(self, topic: str, t_ns: int, record: dict) -> None:
        if self._validators is None:
            self._held.append((topic, t_ns, record))
        else:
            self._decode(topic, t_ns, record)

    def finish(self) -> None:
        if self._validators is None:
            self._start(builtin_protocol())

    def _start(self, protocol) -> None:
        # the receiving node's view of each direction: the vehicle's ECU reads the commands, the controller the status
        self._validators = {topic: RxValidator(protocol, [name]) for topic, name in ((CAN_TX, COMMAND), (CAN_RX, STATUS))
                            if name in protocol.provides}
        held, self._held = self._held, []
        for topic, t_ns, record in held:
            self._decode(topic, t_ns, record)

    def _decode(self, topic: str, t_ns: int, record: dict) -> None:
        validator = self._validators.get(topic)
        if validator is None:
            return
        result = validator.accept(can_message_from_json(record, t_ns / NS_PER_S), t_ns)
        for name, signals in result.messages if result.ok else ():
            self.decoded.append((topic, t_ns, name, signals))


def plot_log_series(series: LogSeries, out_png: Path) -> Path:
    """Two panels sharing the time axis: the track speeds (commanded as lines, measured as dots; left blue,
    right orange) and the safety state as a step plot. Written atomically (save_figure) to ``out_png``."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, (speed_ax, state_ax) = plt.subplots(2, 1, figsize=(10.0, 6.0), dpi=100, sharex=True,
                                             gridspec_kw={"height_ratios": [3, 1]})
    c, m = series.commanded, series.measured
    for side, colour in (("left", "tab:blue"), ("right", "tab:orange")):
        speed_ax.plot(c.t_s, getattr(c, f"{side}_mps"), "-", color=colour, lw=1.2, label=f"{side} commanded")
        speed_ax.plot(m.t_s, getattr(m, f"{side}_mps"), ".", color=colour, ms=2, alpha=0.5, label=f"{side} measured")
    speed_ax.set_ylabel("track speed (m/s)")
    speed_ax.legend(loc="upper right", fontsize=8, ncol=2)
    speed_ax.grid(alpha=0.3)
    speed_ax.set_title(f"{series.path.name}", fontsize=10)
    state_ax.step(series.safety_t_s, series.safety_code, where="post", color="tab:red")
    codes = sorted(series.safety_names)
    state_ax.set_yticks(codes, [series.safety_names[k] for k in codes], fontsize=8)
    state_ax.set_ylabel("safety state")
    state_ax.set_xlabel("log time from the first message (s)")
    state_ax.grid(alpha=0.3)
    fig.tight_layout()
    out_png = save_figure(fig, out_png)
    plt.close(fig)
    return out_png
