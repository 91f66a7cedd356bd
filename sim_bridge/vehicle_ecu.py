"""The vehicle's drive-by-wire ECU and INS/GNSS unit, as the simulator plays them (docs/can_protocol.md).

Receives ``TRACK_SPEED_CMD`` (checked like any receiver: CRC, counter, timeout) and follows it only in
UNMANNED mode with ENABLE set; when no valid command arrived for ``command_timeout_ns`` (100 ms) it
drops the targets to zero on its own and raises the COMMAND_TIMEOUT fault bit — the vehicle stops even
if the controller hangs. Sends VEHICLE_STATUS, IMU_RATES / IMU_ACCEL, ATTITUDE, the four GNSS frames of
each fix (latitude and longitude with one counter value) and the e-stop unit's ESTOP at their DBC cycle
times, each with its alive counter and CRC (the packer fills them). The frames are the vehicle's
protocol (``VehicleProtocol``: its DBC through the signal map; the built-in DBC for the built-in one), so
the simulated vehicle speaks whatever DBC the controller is configured for; messages the map leaves out
are not sent, and sensor values beyond a vehicle signal's DBC range are clipped into it, as a sensor
saturates.

``step(EcuInputs, now_ns) -> list[can.Message]``: the frames due at ``now_ns``; ``receive(msg, now_ns)``
for each frame off the bus. I/O is the caller's, so the ECU runs the same in lockstep tests and in the
real-time ``offroad vehicle-sim`` process.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import can
import numpy as np

from can_dbc.signal_routes import ProtocolEncoder
from can_dbc.values import ECU_COMMAND_TIMEOUT_NS, DriveMode, EstopSource, VehicleFault
from can_dbc.vehicle_protocol import as_protocol
from sim_bridge.sensors.gnss import FixQuality, GnssMeasurement
from sim_bridge.sensors.imu import ImuMeasurement
from vehicle.can_io.rx_validator import RxValidator

PERIODIC = ("VEHICLE_STATUS", "IMU_RATES", "IMU_ACCEL", "ATTITUDE", "ESTOP")


@dataclass(frozen=True)
class EcuInputs:
    """What the ECU's sensors measured this cycle (None: nothing new)."""

    track_speeds_mps: tuple[float, float]
    imu: ImuMeasurement | None = None
    attitude_rpy_rad: tuple[float, float, float] | None = None
    gnss: GnssMeasurement | None = None
    estop_active: bool = False


@dataclass
class EcuState:
    mode: DriveMode = DriveMode.UNMANNED
    target_left_mps: float = 0.0
    target_right_mps: float = 0.0
    last_command_ns: int | None = None
    command_timeouts: int = 0
    timeout_events: list = field(default_factory=list)  # (last valid command ns, zeroed at ns)
    active_commands: int = 0  # valid commands followed with ENABLE = 1 in UNMANNED (engaged, or ramping down)
    max_target_mps: float = 0.0  # the largest track speed target among them
    faults: int = 0
    frames_sent: dict[str, int] = field(default_factory=dict)


class VehicleEcu:
    def __init__(self, db, mode: DriveMode = DriveMode.UNMANNED, command_timeout_ns: int = ECU_COMMAND_TIMEOUT_NS,
                 authenticator=None):
        """``authenticator``: signs the messages it covers (the e-stop unit's ESTOP: can_dbc/secoc.py)."""
        self.protocol = protocol = as_protocol(db)
        self._db = protocol.controller_db
        self._encoder = ProtocolEncoder(protocol, clip=True, authenticator=authenticator)
        self._rx = RxValidator(protocol, [n for n in ("TRACK_SPEED_CMD", "CONTROLLER_HEARTBEAT") if n in protocol.provides])
        self.state = EcuState(mode=mode)
        self._timeout_ns = command_timeout_ns
        self._periodic = {name: protocol.cycle_time_ns(name) for name in PERIODIC if name in protocol.provides}
        status = protocol.messages.get("VEHICLE_STATUS")
        # a vehicle whose drive mode has no ESTOP value reports its mode as it was (its ESTOP message says the
        # rest); False as well for an e-stop radio that only the controller hears (its ESTOP frame the one path)
        self.estop_in_drive_mode = status is None or all(lk.can_send(DriveMode.ESTOP) for lk in status.links
                                                         if lk.controller_signal == "DRIVE_MODE")
        self._next_due: dict[str, int] = {}
        self._gnss_counter = 0

    @property
    def rejections(self):
        return self._rx.rejections

    def set_mode(self, mode: DriveMode) -> None:
        self.state.mode = DriveMode(mode)

    def receive(self, msg: can.Message, now_ns: int) -> None:
        result = self._rx.accept(msg, now_ns)
        if not result.ok:
            if result.name is not None and "TRACK_SPEED_CMD" in {m.name for m in self.protocol.feeding(result.name)}:
                self.state.faults |= VehicleFault.COMMAND_CRC
            return
        commands = [signals for name, signals in result.messages if name == "TRACK_SPEED_CMD"]
        if not commands:
            return
        s = commands[-1]
        self.state.last_command_ns = now_ns
        active = int(s["ENABLE"]) == 1 and self.state.mode == DriveMode.UNMANNED
        left, right = float(s["LEFT_SPEED_CMD"]), float(s["RIGHT_SPEED_CMD"])
        if not (math.isfinite(left) and math.isfinite(right)):
            active = False
        self.state.target_left_mps, self.state.target_right_mps = (left, right) if active else (0.0, 0.0)
        if active:
            self.state.active_commands += 1
            self.state.max_target_mps = max(self.state.max_target_mps, abs(left), abs(right))
        self.state.faults &= ~int(VehicleFault.COMMAND_TIMEOUT)

    def targets(self, now_ns: int) -> tuple[float, float]:
        """Track speed targets for the drives; zero without a fresh valid command or outside UNMANNED."""
        st = self.state
        if st.mode != DriveMode.UNMANNED:
            return 0.0, 0.0
        if st.last_command_ns is None or now_ns - st.last_command_ns > self._timeout_ns:
            if st.last_command_ns is not None and not st.faults & VehicleFault.COMMAND_TIMEOUT:
                st.command_timeouts += 1
                st.timeout_events.append((st.last_command_ns, now_ns))
            if st.last_command_ns is not None:
                st.faults |= VehicleFault.COMMAND_TIMEOUT
            st.target_left_mps = st.target_right_mps = 0.0
        return st.target_left_mps, st.target_right_mps

    def _due(self, name: str, now_ns: int) -> bool:
        """True once per cycle time; the schedule is absolute (no drift), restarting after a gap. False for a
        message this vehicle's protocol does not carry."""
        if name not in self._periodic:
            return False
        nxt = self._next_due.get(name)
        if nxt is not None and now_ns < nxt:
            return False
        period = self._periodic[name]
        nxt = now_ns if nxt is None else nxt
        self._next_due[name] = nxt + period if nxt + period > now_ns else now_ns + period
        return True

    def _pack(self, name: str, signals: dict, now_ns: int, counter: int | None = None) -> list[can.Message]:
        if name not in self.protocol.provides:
            return []
        message = self._db.get_message_by_name(name)
        clipped = {}
        for sig in message.signals:
            if sig.name in signals:
                v = signals[sig.name]
                lo, hi = sig.minimum, sig.maximum
                if isinstance(v, float):
                    v = min(max(v if math.isfinite(v) else 0.0, lo if lo is not None else v), hi if hi is not None else v)
                clipped[sig.name] = v
        self.state.frames_sent[name] = self.state.frames_sent.get(name, 0) + 1
        return self._encoder.encode(name, clipped, counter=counter, timestamp_s=now_ns / 1e9)

    def step(self, inputs: EcuInputs, now_ns: int) -> list[can.Message]:
        """The frames due at ``now_ns`` (sensor frames only where the sensor has a new sample)."""
        self.targets(now_ns)  # timeout bookkeeping even when no frame is due
        st = self.state
        out = []
        mode = DriveMode.ESTOP if inputs.estop_active and self.estop_in_drive_mode else st.mode
        if self._due("ESTOP", now_ns):
            out.extend(self._pack("ESTOP", {"ESTOP_ACTIVE": int(inputs.estop_active),
                                            "ESTOP_SOURCE": int(EstopSource.BUTTON if inputs.estop_active else EstopSource.NONE)}, now_ns))
        if self._due("VEHICLE_STATUS", now_ns):
            left, right = inputs.track_speeds_mps
            out.extend(self._pack("VEHICLE_STATUS", {"DRIVE_MODE": int(mode), "VEHICLE_FAULTS": st.faults,
                                                     "LEFT_SPEED_MEAS": float(left),
                                                     "RIGHT_SPEED_MEAS": float(right)}, now_ns))
        if inputs.imu is not None:
            if self._due("IMU_RATES", now_ns):
                g = inputs.imu.angular_velocity_radps
                out.extend(self._pack("IMU_RATES", {"GYRO_X": float(g[0]), "GYRO_Y": float(g[1]),
                                                    "GYRO_Z": float(g[2])}, now_ns))
            if self._due("IMU_ACCEL", now_ns):
                a = inputs.imu.linear_acceleration_mps2
                out.extend(self._pack("IMU_ACCEL", {"ACCEL_X": float(a[0]), "ACCEL_Y": float(a[1]),
                                                    "ACCEL_Z": float(a[2])}, now_ns))
        if inputs.attitude_rpy_rad is not None and self._due("ATTITUDE", now_ns):
            r, p, y = inputs.attitude_rpy_rad
            y = math.atan2(math.sin(y), math.cos(y))
            out.extend(self._pack("ATTITUDE", {"ROLL": float(r), "PITCH": float(p), "YAW": float(y)}, now_ns))
        if inputs.gnss is not None:
            out.extend(self._gnss_frames(inputs.gnss, now_ns))
        return out

    def _gnss_frames(self, m: GnssMeasurement, now_ns: int) -> list[can.Message]:
        out = self._pack("GNSS_STATUS", {"FIX_TYPE": int(m.fix), "SATELLITES": int(m.satellites),
                                         "HDOP": float(m.hdop)}, now_ns)
        if m.fix == FixQuality.NO_FIX or not np.isfinite(m.latitude_deg):
            return out
        self._gnss_counter = (self._gnss_counter + 1) % 16
        c = self._gnss_counter
        ve, vn, vu = m.velocity_enu_mps  # velocity first: the position pair completes the epoch
        out.extend(self._pack("GNSS_VELOCITY", {"VEL_EAST": float(ve), "VEL_NORTH": float(vn), "VEL_UP": float(vu)},
                              now_ns))
        out.extend(self._pack("GNSS_LATITUDE", {"LATITUDE": float(m.latitude_deg), "ALTITUDE": float(m.altitude_m)},
                              now_ns, counter=c))
        out.extend(self._pack("GNSS_LONGITUDE", {"LONGITUDE": float(m.longitude_deg),
                                                 "HORIZONTAL_STD": float(m.horizontal_std_m)}, now_ns, counter=c))
        return out
