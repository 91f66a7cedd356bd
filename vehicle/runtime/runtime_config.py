"""The onboard process's configuration: one TOML file per deployment (docs/design.md §4), validated at start.

Every section is optional except the route; an error names the key and the allowed range
(foundation.config). Example (`deploy/config.example.toml`):

    [can]
    interface = "socketcan"
    channel = "can0"
    [route]
    file = "/etc/offroad-pilot/route.gpx"
    [log]
    directory = "/var/log/offroad-pilot"
"""

from __future__ import annotations

from pathlib import Path
from typing import Literal

import pydantic
from pydantic import Field

from foundation.config import StrictModel
from foundation.mcap.live_view import LiveConfig
from foundation.rates import STALE_AFTER_PERIODS, rate
from foundation.vehicle_config import VehicleConfig
from perception.map_config import MapConfig
from planning.paper_weights import PAPER_WEIGHTS
from planning.weights.weight_config import WeightConfig
from vehicle.control.tracker_config import TrackerConfig
from vehicle.estimation import EstimatorConfig
from vehicle.estimation.estimator_config import sensor_timeouts_s
from vehicle.estimation.imu_attitude_config import ImuAttitudeConfig
from vehicle.gnss.nmea_config import NmeaConfig
from vehicle.logging.runtime_log import LoggingConfig
from vehicle.pointcloud.lidar_config import LidarConfig
from vehicle.safety.immobilisation import ImmobilisationConfig
from vehicle.service.notifier import ServiceConfig


class CanConfig(StrictModel):
    interface: Literal["socketcan", "udp_multicast", "virtual"] = "socketcan"
    channel: str = Field("can0", min_length=1, max_length=64)
    bitrate: int = Field(500_000, ge=10_000, le=1_000_000,
                         description="set when the link is brought up (`offroad can-setup`, the unit's ExecStartPre)")
    restart_ms: int = Field(100, ge=0, le=10_000, description="automatic bus-off recovery after this long (0: none)")
    receive_filters: bool = Field(
        True, description="the kernel passes only the vehicle messages the controller reads (SocketCAN filters)")
    dbc: tuple[str, ...] = Field(
        ("builtin",), min_length=1, max_length=16,
        description="the vehicle's DBC file(s); \"builtin\" is the packaged tracked_vehicle.dbc (docs/deploy.md)")
    signal_map: Path | None = Field(
        None, description="TOML from the controller's signals to the vehicle's (can_dbc/signal_map.py); None: the "
                          "built-in map, valid with dbc = \"builtin\" only")

    secoc_key_file: Path | None = Field(
        None, description="authenticated mode (AUTOSAR SecOC manner, can_dbc/secoc.py): the shared 128-bit key "
                          "(32 hex characters, not readable by others); secoc_messages must then verify")
    secoc_messages: tuple[str, ...] = Field(
        ("ESTOP", "OPERATOR_REQUEST"), min_length=1, max_length=16,
        description="the vehicle messages whose MAC must verify with the key (each with freshness_signal and "
                    "mac_signal in its protection)")
    secoc_freshness_file: Path = Field(
        Path("/var/lib/offroad-pilot/secoc_freshness.json"),
        description="with secoc_key_file: the receiver's last accepted freshness per message, kept across restarts "
                    "(vehicle/can_io/secoc_freshness.py; under the unit's StateDirectory). No file: a first start; "
                    "one that does not read refuses the start until the operator removes it")
    secoc_freshness_margin: int = Field(
        64, ge=1, le=1 << 20,
        description="a restarted receiver refuses every value up to the file's + this (those accepted after its "
                    "last write); at least ⌈2 × write period / cycle⌉ of the fastest authenticated message")
    secoc_freshness_write_period_s: float = Field(
        1.0, gt=0.0, le=60.0, description="how often, at most, the freshness state is written (off the loop)")

    @pydantic.field_validator("dbc", mode="before")
    @classmethod
    def _one_or_more(cls, dbc):
        return (dbc,) if isinstance(dbc, (str, Path)) else dbc

    @pydantic.field_validator("channel")
    @classmethod
    def _an_interface_name(cls, channel: str) -> str:
        if any(c.isspace() or c in "/;|&$`'\"" for c in channel):
            raise ValueError(f"{channel!r} is not a network interface name")
        return channel


class RouteConfig(StrictModel):
    file: Path = Field(description="GPX or CSV (lat, lon) of the global route")
    max_point_gap_m: float = Field(1000.0, gt=0.0, le=100_000.0)
    origin_latitude_deg: float | None = Field(None, ge=-90.0, le=90.0,
                                              description="local frame origin (default: the route's first point)")
    origin_longitude_deg: float | None = Field(None, ge=-180.0, le=180.0)




class PlannerConfig(StrictModel):
    kind: Literal["primitives", "route"] = Field(
        "primitives", description="primitives: the primitive planner (paper §4.3, on the perception maps when a "
                                  "LiDAR source is configured, flat layers otherwise); route: the route planner "
                                  "alone (planning/route/reference_planner.py), for runs without the primitive library")
    vehicle: Literal["tracked", "wheeled"] = Field(
        "tracked", description="vehicle model of the primitive library; the runtime commands track speeds, so "
                               "only a tracked library can drive it (a wheeled one is refused at start)")
    library: Path | None = Field(None, description="primitive library .npz (default: the one shipped for `vehicle`)")
    weights: tuple[float, float, float, float] = Field(
        PAPER_WEIGHTS["base"], description="fixed cost weights (w_h, w_r, w_Γ, w_s), eq. 15; default: the paper's base row")
    selection: Literal["stages", "costs"] = Field(
        "stages", description="how the primitive planner narrows its candidates before the costs: 'stages' — the "
                              "stage cascade (drivable, stop, keep moving, goal, progress, corridor; J_Γ along the "
                              "route; speed the reference's); 'costs' — only what must never be driven is filtered "
                              "(not drivable, over the roll limit, off the map, on an obstacle, past the goal) and "
                              "J_Γ is measured against the timed reference at the same time steps, so the weights "
                              "choose among hundreds of candidates and set the speed (planning/hard_filters.py)")
    corridor_m: float = Field(3.0, gt=0.0, le=50.0, description="'stages': candidate end points farther off the "
                                                                "route are out")
    max_roll_deg: float = Field(15.0, gt=0.0, le=45.0,
                                description="candidates whose tracks straddle a steeper cross slope are out")
    cruise_speed_mps: float = Field(5.0, gt=0.0, le=12.0)
    max_lateral_accel_mps2: float = Field(1.0, gt=0.0, le=4.0)
    accel_mps2: float = Field(0.8, gt=0.0, le=4.0)
    brake_decel_mps2: float = Field(0.8, gt=0.0, le=4.0)
    threaded: bool = Field(True, description="own thread (onboard); false: inline every 10th cycle (replay)")
    weight_mode: Literal["auto", "adaptive", "fixed"] = Field(
        "auto", description="adaptive: the paper's planner — the CNN-LSTM's prediction on the maps, the weights "
                           "learned from it (eq. 21, own thread) and used by the primitive planner; fixed: "
                           "`weights` always; auto (default): adaptive where the planner gets maps ([lidar] source), "
                           "fixed otherwise (adaptive without maps is refused at start). Auto is the default because "
                           "the adaptive planner drives every scenario to its goal (`offroad eval closedloop`, "
                           "docs/RESULTS.md)")
    model: Path | None = Field(
        None, description="the CNN-LSTM: a model .pt (torch) or an exported ONNX directory (onnxruntime); "
                          "default: the shipped model's ONNX export")
    learner: WeightConfig = WeightConfig()


def plan_timeout_ns(periods: int) -> int:
    """How old the newest plan may be at ``[safety] plan_timeout_periods`` planner periods."""
    return periods * rate("planner").period_ns


class SafetyConfig(StrictModel):
    engage_when_ready: bool = Field(
        False, description="raise one engage request the first time everything is ready (HIL, tests); "
                           "never again after a stop — a restart or an operator request re-engages; an operator's "
                           "engagement before it takes its place")
    input_timeout_periods: int = Field(
        STALE_AFTER_PERIODS, ge=1, le=20, strict=True,  # strict: `true` is not a count of periods
        description="a required feedback message (VEHICLE_STATUS, IMU, ATTITUDE, ESTOP) is stale, and the "
                    "vehicle stops, once its last valid frame is older than this many of its DBC cycle times "
                    "(default: the rate table's 3 — 30 ms for the 100 Hz IMU). Raise it only for a bench whose "
                    "simulated ECU shares a host that cannot keep it real-time (docs/hil.md). It also sets the "
                    "[estimator] imu_timeout_s, attitude_timeout_s and odometry_timeout_s the file leaves out")
    plan_timeout_periods: int = Field(
        STALE_AFTER_PERIODS, ge=1, le=20, strict=True,
        description="the plan is stale, and the vehicle stops, once the newest one is older than this many "
                    "planner periods (default: the rate table's 3 — 300 ms at 10 Hz). Raise it only for a bench "
                    "whose host stalls the planner (docs/hil.md). It also sets the [tracker] max_plan_age_s the "
                    "file leaves out")
    immobilisation: ImmobilisationConfig = Field(
        ImmobilisationConfig(), description="when the tracks drive and the vehicle does not move, the gate stops "
                                             "(vehicle/safety/immobilisation.py)")
    estop_silence: Literal["soft_stop", "estop"] = Field(
        "soft_stop", description="what a silent e-stop unit (its ESTOP frame stale) stops with: soft_stop — the "
                                 "jerk-limited ramp, as for any stale input (5 m/s: 3.9 s, 10.5 m); estop — at "
                                 "once, as if pressed, where the operator's e-stop radio is the safety function "
                                 "(docs/hil.md, E-stop silence)")


def _defaults_follow(data, periods_key: str, section: str, section_cls, defaults_at) -> object:
    """The file's data (a dict, whose sections may be models) with ``[section]``'s values
    ``defaults_at(periods)`` wherever the file leaves them out, when ``[safety] periods_key`` is a valid
    count other than the default 3 (a bad value is left for the field itself to report)."""
    if not isinstance(data, dict):
        return data
    safety = data.get("safety", {})
    periods = safety.get(periods_key) if isinstance(safety, dict) else getattr(safety, periods_key, None)
    if isinstance(periods, bool) or not isinstance(periods, int) or periods == STALE_AFTER_PERIODS or periods < 1:
        return data
    values = defaults_at(periods)
    given = data.get(section, {})
    if isinstance(given, section_cls):
        update = {k: v for k, v in values.items() if k not in given.model_fields_set}
        return {**data, section: given.model_copy(update=update)}
    if isinstance(given, dict):
        return {**data, section: {**values, **given}}
    return data


class ControlConfig(StrictModel):
    """The running service's local control socket (``offroad ctl``, vehicle/service/control_socket.py)."""

    socket: Path | None = Field(None, description="the Unix socket `offroad ctl` talks to (None: no socket); "
                                                  "onboard /run/offroad-pilot/control.sock (the unit's "
                                                  "RuntimeDirectory)")
    socket_mode: int = Field(0o660, ge=0o600, le=0o770,
                             description="the socket's permission bits: who may open it may engage the vehicle, "
                                         "so never others (at most 0o770)")
    answer_timeout_s: float = Field(2.0, gt=0.0, le=30.0,
                                    description="how long a request waits for the control loop's answer")

    @pydantic.field_validator("socket_mode")
    @classmethod
    def _owner_may_use_it(cls, mode: int) -> int:
        if mode & 0o600 != 0o600:
            raise ValueError(f"socket_mode {oct(mode)} must let the service's user read and write it (0o600)")
        return mode


class RealtimeConfig(StrictModel):
    """Real-time scheduling set per thread by the code (foundation/realtime/thread_scheduling.py) and the
    memory lock. A policy or a lock the process may not take refuses the start, naming the limit."""

    policy: Literal["none", "fifo", "rr"] = Field(
        "none", description="the control loop's and the CAN receive thread's policy; every other thread "
                            "SCHED_OTHER (none: nothing changed, a bench or a desktop)")
    control_priority: int = Field(40, ge=1, le=99, description="the 100 Hz loop's real-time priority")
    receive_priority: int = Field(45, ge=1, le=99,
                                  description="the CAN receive thread's: above the loop, so each frame is "
                                              "stamped as it arrives")
    background_priority: int = Field(
        5, ge=0, le=98, description="every other thread's: 0 SCHED_OTHER; 1 and above SCHED_RR at this priority, "
                                    "below the loop's and above every ordinary process")
    lock_memory: bool = Field(False, description="mlockall(MCL_CURRENT | MCL_FUTURE | MCL_ONFAULT): no page "
                                                 "the process has touched is swapped out")


    @pydantic.model_validator(mode="after")
    def _loop_above_the_background(self):
        if self.background_priority and self.background_priority >= min(self.control_priority, self.receive_priority):
            raise ValueError(f"background_priority {self.background_priority} must be below control_priority "
                             f"{self.control_priority} and receive_priority {self.receive_priority}")
        return self


class RuntimeConfig(StrictModel):
    """The whole file. ``[safety] input_timeout_periods`` other than 3 also sets the ``[estimator]``
    sensor timeouts the file leaves out to as many periods, so one key moves every staleness limit of
    the inputs (a sensor stale in the estimator would stop the vehicle as surely as a stale frame);
    ``[safety] plan_timeout_periods`` other than 3 sets the ``[tracker] max_plan_age_s`` it leaves out
    (a trajectory the tracker refuses as old stops the vehicle as surely as a stale plan)."""

    @pydantic.model_validator(mode="before")
    @classmethod
    def _limits_follow_the_timeout_periods(cls, data):
        data = _defaults_follow(data, "input_timeout_periods", "estimator", EstimatorConfig, sensor_timeouts_s)
        return _defaults_follow(data, "plan_timeout_periods", "tracker", TrackerConfig,
                                lambda periods: {"max_plan_age_s": plan_timeout_ns(periods) / 1e9})

    can: CanConfig = CanConfig()
    vehicle: VehicleConfig = VehicleConfig()
    route: RouteConfig
    estimator: EstimatorConfig = EstimatorConfig()
    tracker: TrackerConfig = TrackerConfig()
    planner: PlannerConfig = PlannerConfig()
    lidar: LidarConfig = LidarConfig()
    imu_attitude: ImuAttitudeConfig = Field(
        ImuAttitudeConfig(), description="roll and pitch from the IMU where the vehicle sends no ATTITUDE")
    nmea: NmeaConfig | None = Field(None, description="GNSS from an NMEA 0183 receiver (serial or UDP) in place of "
                                                     "the CAN GNSS frames (None: the CAN frames)")
    control: ControlConfig = ControlConfig()
    maps: MapConfig = MapConfig()
    log: LoggingConfig = LoggingConfig()
    service: ServiceConfig = ServiceConfig()
    safety: SafetyConfig = SafetyConfig()
    realtime: RealtimeConfig = RealtimeConfig()
    live: LiveConfig = Field(LiveConfig(), description="where `offroad run --live` serves the log's channels")
