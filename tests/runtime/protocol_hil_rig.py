"""The lockstep HIL rig of a vehicle that speaks a third-party DBC: the controller assembled as `offroad run`
assembles it from a deployment configuration ([can] dbc + signal_map, [nmea] over UDP, [lidar] over UDP with
a vendor calibration file, a run log), the simulated vehicle speaking the same protocol, and on the bus's
side the vehicle's other devices: a GNSS receiver writing NMEA, a calibrated LiDAR sending Velodyne packets
and an operator panel.

The GNSS receiver and the LiDAR are nodes of the lockstep loop (``LockstepHil.nodes``, stepped after the
vehicle and before the controller each 10 ms cycle):

- ``NmeaReceiver``: each 100 ms epoch the simulator's own GNSS sensor measures (``SimulatedVehicle.last_gnss``,
  the measurement the ECU would have packed into GNSS frames, which this protocol does not carry) goes out
  through an ``NmeaUdpSender`` as GGA, RMC, VTG, GST (no HDT: the receiver has no heading) in one UDP
  datagram to the controller's NMEA source on 127.0.0.1, whose receive thread stamps it with the lockstep
  clock;
- ``CalibratedLidarSensor``: each revolution the simulator's LiDAR (the ``CalibratedLidar`` that
  ``SimulatedVehicle(lidar_calibration=...)`` builds, casting the calibration file's rays) completes goes
  out as that model's packets to the controller's point-cloud source on 127.0.0.1 (``[lidar] port = 0``:
  the port it bound), decoded there by velodyne-decoder with the same file.

Both wait, after sending, until the receive thread has taken every byte (the NMEA decoder's byte count, the
LiDAR decoder's packet and revolution counts) before the loop goes on: the lockstep clock stands still
meanwhile, so each datagram is stamped with the cycle it was sent in and the run is the same every time,
however the threads are scheduled. Loopback only: nothing is sent to any other address.
"""

from __future__ import annotations

import datetime
import socket
import time
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from can_dbc.values import DriveMode, OperatorRequest
from foundation.geo.local_utm import LocalUtmFrame
from foundation.mcap.run_context import write_run_context
from lab.harness.lockstep_hil import LockstepHil
from perception.ego_state import lidar_mount
from perception.map_builder import MapBuilder
from sim_bridge.human.human_config import HumanConfig
from sim_bridge.human.human_driver import HumanDriver
from sim_bridge.lidar_packets import CalibratedLidar
from sim_bridge.lidar_packets.calibrated import encode_lidar_scan
from sim_bridge.operator_panel import OperatorPanel
from sim_bridge.sensors.nmea_udp_sender import NmeaUdpSender
from sim_bridge.sim_config import LidarConfig as SimLidarConfig
from sim_bridge.sim_config import SimConfig, TerrainConfig
from sim_bridge.simulated_vehicle import SimulatedVehicle
from sim_bridge.terrain.registry import make_scenario
from vehicle.gnss.factory import open_nmea_source
from vehicle.gnss.nmea_config import NmeaConfig
from vehicle.logging.runtime_log import RuntimeLog
from vehicle.pointcloud.configured_source import point_cloud_source
from vehicle.pointcloud.laser_calibration import load_calibration
from vehicle.pointcloud.lidar_config import LidarConfig
from vehicle.runtime.build import build_controller, build_planner, vehicle_protocol
from vehicle.runtime.log_records import write_can_protocol
from vehicle.runtime.perception_planner import PerceptionPlanner
from vehicle.runtime.runtime_config import CanConfig, PlannerConfig, RouteConfig, RuntimeConfig, SafetyConfig

DATA = Path(__file__).resolve().parents[1] / "data"
COMMA_BODY_DBC = DATA / "third_party" / "opendbc" / "comma_body.dbc"
COMMA_BODY_MAP = DATA / "vehicle_protocols" / "comma_body.toml"
LOOPBACK = "127.0.0.1"
START_UTC = datetime.datetime(2026, 12, 24, 6, 0, 0, tzinfo=datetime.timezone.utc)  # the receiver's clock at t = 0
CYCLE_NS = 10_000_000
WAIT_S = 10.0  # the most a receive thread may take to read what was sent to it (loopback: well under 1 ms)


def wait_until(predicate, what: str) -> None:
    deadline = time.monotonic() + WAIT_S
    while not predicate():
        if time.monotonic() > deadline:
            raise AssertionError(f"{what}: not received within {WAIT_S} s")
        time.sleep(0.0002)


class SimClock:
    """The lockstep simulation clock, for the receive threads' stamps (0 until the loop exists)."""

    def __init__(self) -> None:
        self.hil: LockstepHil | None = None

    def __call__(self) -> int:
        return 0 if self.hil is None else self.hil.now_ns


class NmeaReceiver:
    """The GNSS receiver on the vehicle: each new measurement (``vehicle.last_gnss``, reset to None once sent,
    as `offroad vehicle-sim` does) as one NMEA epoch datagram to ``port``, UTC ``START_UTC`` + its stamp."""

    def __init__(self, vehicle: SimulatedVehicle, source, port: int) -> None:
        self.vehicle, self.source = vehicle, source
        self.sender = NmeaUdpSender(LOOPBACK, port, START_UTC)
        self.sender.bind(vehicle.frame)
        self.epochs = 0
        self.bytes = 0

    def step(self, now_ns: int) -> list:
        m, self.vehicle.last_gnss = self.vehicle.last_gnss, None
        if m is not None:
            self.bytes += self.sender.send(m)
            self.epochs = self.sender.epochs_sent
            wait_until(lambda: self.source.stats.bytes == self.bytes, f"NMEA epoch {self.epochs}")
        return []

    def close(self) -> None:
        self.sender.close()


class CalibratedLidarSensor:
    """The LiDAR on the vehicle: each revolution the simulator completes, as the calibration's packets to ``port``."""

    def __init__(self, vehicle: SimulatedVehicle, calibration, source, port: int) -> None:
        self.vehicle, self.calibration, self.source, self.port = vehicle, calibration, source, port
        self.socket = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
        self.revolutions = 0
        self.packets = 0
        self.last_scan = None  # the newest revolution sent (the simulator's points, before the packets)

    def step(self, now_ns: int) -> list:
        scan, self.vehicle.last_scan = self.vehicle.last_scan, None
        if scan is not None:
            self.last_scan = scan
            packets = encode_lidar_scan(scan, self.calibration)
            for p in packets:
                self.socket.sendto(p, (LOOPBACK, self.port))
            self.revolutions += 1
            self.packets += len(packets)
            sent = (self.packets, self.revolutions)
            wait_until(lambda: (self.source.stats.packets, self.source.stats.frames) == sent,
                       f"LiDAR revolution {self.revolutions}")
        return []

    def close(self) -> None:
        self.socket.close()


@dataclass
class Cycle:
    """One 10 ms cycle as the loop saw it after the controller's step."""

    t_ns: int
    state: str
    left_mps: float
    right_mps: float
    speed_mps: float
    xy: np.ndarray  # the vehicle's true position after the cycle's physics
    mode: str
    applied: tuple[float, float]  # the track speeds the drives got this cycle (the ECU's targets, or the person's)
    sent: list = field(default_factory=list)  # the frames the controller put on the bus this cycle


class ProtocolHil:
    """The rig (module docstring). ``lidar_steps``: azimuth columns per revolution (a multiple of the model's
    firings per packet); ``extent_m``: the `base` terrain's size (its route runs 160 m at 200 m)."""

    def __init__(self, out_dir: Path, calibration_file: str, model: str = "vlp32c", lidar_steps: int = 240,
                 extent_m: float = 200.0, seed: int = 0) -> None:
        self.scenario = make_scenario("base", seed=seed, extent_m=extent_m)
        route = self.scenario.route_xy_m
        self.config = RuntimeConfig(
            can=CanConfig(interface="virtual", dbc=(str(COMMA_BODY_DBC), "builtin"), signal_map=COMMA_BODY_MAP),
            route=RouteConfig(file="scenario-route"), planner=PlannerConfig(kind="route"),
            safety=SafetyConfig(engage_when_ready=False),
            nmea=NmeaConfig(source="udp", bind_host=LOOPBACK, port=0),
            lidar=LidarConfig(source="udp", model=model, calibration_file=calibration_file, host=LOOPBACK,
                              port=0, azimuth_steps=lidar_steps, record_packets=True))
        cfg = self.config
        self.protocol = vehicle_protocol(cfg)
        self.frame = LocalUtmFrame(self.scenario.origin_lat_deg, self.scenario.origin_lon_deg)
        self.clock = SimClock()
        self.log = RuntimeLog(out_dir, prefix=f"hil_{self.scenario.name}", fsync=False)
        self.lidar_source = point_cloud_source(cfg.lidar, self.log, clock_ns=self.clock)
        self.planner = PerceptionPlanner(build_planner(cfg, route), self.lidar_source,
                                         MapBuilder(cfg.maps, lidar_mount(cfg.vehicle.geometry)), route, self.log)
        self.nmea = open_nmea_source(cfg.nmea, self.frame, clock=self.clock)
        self.controller = build_controller(cfg, self.protocol, route, self.frame, log=self.log, planner=self.planner,
                                           threaded=False, nmea=self.nmea)
        # The simulated vehicle: MANNED at first, its LiDAR the calibration file's lasers
        self.calibration = load_calibration(model, calibration_file)
        sim = SimConfig(seed=seed, terrain=TerrainConfig(extent_m=extent_m))
        sim_lidar = SimLidarConfig(beams=self.calibration.n_lasers, azimuth_steps=lidar_steps)
        self.vehicle = SimulatedVehicle(self.scenario, sim, self.protocol, mode=DriveMode.MANNED,
                                        lidar_config=sim_lidar, lidar_sweep=True, lidar_calibration=self.calibration)
        assert isinstance(self.vehicle.lidar, CalibratedLidar)
        self.human = HumanDriver(self.scenario, HumanConfig(seed=seed), cfg.vehicle.geometry.track_gauge_m)
        self.hil = LockstepHil(self.controller, self.vehicle)
        self.hil.keep_sent = True
        self.clock.hil = self.hil
        self.receiver = NmeaReceiver(self.vehicle, self.nmea, self.nmea.transport.port)
        self.lidar = CalibratedLidarSensor(self.vehicle, self.calibration, self.lidar_source, self.lidar_source.port)
        self.panel = OperatorPanel(self.protocol)
        self.hil.nodes += [self.receiver, self.lidar, self.panel]
        write_run_context(self.log, route, cfg.maps, self.hil.now_ns, self.scenario.name)
        write_can_protocol(self.log, self.protocol, self.hil.now_ns)  # as `offroad run`: how to read the frames later
        self.cycles: list[Cycle] = []
        self.closed = False

    @property
    def t_s(self) -> float:
        return self.hil.now_ns / 1e9

    def run(self, seconds: float) -> None:
        """``seconds`` of lockstep cycles; a person at the controls while the ECU is MANNED."""
        for _ in range(int(round(seconds * 1e9 / CYCLE_NS))):
            v = self.vehicle
            if v.mode == DriveMode.MANNED:
                v.driver_targets = self.human.step(v.truth(), self.hil.now_ns)
            now = self.hil.now_ns
            sent_before = len(self.hil.sent_by_controller)
            self.hil.step()
            out, truth = self.controller.gate_output, v.truth()
            self.cycles.append(Cycle(now, out.state.name, out.left_mps, out.right_mps,
                                     float(np.hypot(*truth.velocity_mps[:2])), truth.position_m[:2].copy(),
                                     v.mode.name, v.applied_targets, self.hil.sent_by_controller[sent_before:]))

    def press(self, button: OperatorRequest, hold_s: float = 0.2) -> list[tuple[int, str, str]]:
        """Hold ``button`` on the panel for ``hold_s``, release it for as long; the controller's events meanwhile."""
        since = len(self.controller.stats.events)
        self.panel.held = button
        self.run(hold_s)
        self.panel.held = OperatorRequest.NONE
        self.run(hold_s)
        return self.controller.stats.events[since:]

    def close(self) -> None:
        """Stop everything and close the log (idempotent)."""
        if self.closed:
            return
        self.closed = True
        self.receiver.close()
        self.lidar.close()
        self.hil.close()
        self.controller.planner.close()
        self.nmea.close()
        self.lidar_source.close()
        self.vehicle.close()
        self.log.close()
