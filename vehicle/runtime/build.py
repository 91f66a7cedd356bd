"""Assemble the controller from a RuntimeConfig (the one place that knows every stage's constructor)."""

from __future__ import annotations

from can_dbc.vehicle_protocol import VehicleProtocol, as_protocol, controller_limits_from, load_protocol
from foundation.geo.local_utm import LocalUtmFrame
from foundation.rates import rate
from perception.grid_geometry import GridGeometry
from planning.route.reference_planner import RoutePlannerConfig, RouteTrajectoryPlanner
from planning.weights.weight_config import WeightConfig
from vehicle.control.track_speed_retimer import TrackSpeedRetimer
from vehicle.control.trajectory_tracker import TrajectoryTracker
from vehicle.estimation import EstimatorConfig, StateEstimator
from vehicle.runtime.controller import Controller
from vehicle.runtime.planner_slot import PlannerSlot
from vehicle.runtime.runtime_config import PlannerConfig, RuntimeConfig, plan_timeout_ns
from vehicle.safety.gate import SafetyGate
from vehicle.safety.immobilisation import ImmobilisationMonitor

CYCLE_NS = rate("control").period_ns


def vehicle_protocol(config: RuntimeConfig) -> VehicleProtocol:
    """The vehicle's CAN protocol of ``[can] dbc`` and ``[can] signal_map``, checked against the vehicle's
    limits (the track speeds it sends and must see); ``ProtocolError`` naming what does not fit."""
    return load_protocol(config.can.dbc, config.can.signal_map,
                         controller_limits_from(config.vehicle.limits.max_track_speed_mps))


def without_ins(estimator: EstimatorConfig) -> EstimatorConfig:
    """``estimator`` for a vehicle without an INS attitude: not expected as a sensor, not a heading source."""
    return estimator.model_copy(update={
        "expected_sensors": tuple(s for s in estimator.expected_sensors if s != "attitude"),
        "initial_heading_sources": tuple(s for s in estimator.initial_heading_sources if s != "attitude")})


def route_planner(config: RuntimeConfig, route_xy_m) -> RouteTrajectoryPlanner:
    """The route planner of ``[planner]``, capped by the vehicle's limits."""
    p, limits = config.planner, config.vehicle.limits
    return RouteTrajectoryPlanner(route_xy_m, RoutePlannerConfig(
        cruise_speed_mps=min(p.cruise_speed_mps, limits.max_speed_mps),
        max_lateral_accel_mps2=p.max_lateral_accel_mps2, accel_mps2=min(p.accel_mps2, limits.max_accel_mps2),
        brake_decel_mps2=min(p.brake_decel_mps2, limits.max_accel_mps2)))


def build_planner(config: RuntimeConfig, route_xy_m, clusters=None):
    """The 10 Hz planner of ``[planner]``. A primitive library that is missing, unreadable, for another
    vehicle or for a wheeled vehicle raises here (LibraryError / ValueError naming the file and key),
    before anything is sent. ``clusters``: warmed-up behaviour clusters to share (demo --all). The clusters'
    farthest-point orders come from the files shipped for the shipped library, else from the cache directory
    (``OFFROAD_CACHE_DIR`` or systemd's ``CACHE_DIRECTORY``), where a library's first start writes them."""
    p = config.planner
    if p.kind == "route":
        return route_planner(config, route_xy_m)
    if p.vehicle != "tracked":
        raise ValueError(f"[planner] vehicle = {p.vehicle!r}: this runtime commands track speeds; a {p.vehicle} "
                         f"library's primitives cannot be driven by it (use vehicle = 'tracked')")
    if sum(p.weights) <= 0 or min(p.weights) < 0:
        raise ValueError(f"[planner] weights {p.weights}: need 4 values ≥ 0 with a positive sum")
    from planning.clusters.segment_orders import cache_directory
    from planning.primitive_planner import PrimitivePlanner
    from planning.primitives.library import PrimitiveLibrary, default_library_path

    library = clusters.library if clusters is not None else PrimitiveLibrary.load(
        p.library or default_library_path(p.vehicle), vehicle=p.vehicle)
    return PrimitivePlanner(library, route_xy_m, weights=p.weights, grid=config.maps.grid,
                            reference_config=route_planner(config, route_xy_m).config, corridor_m=p.corridor_m,
                            max_roll_deg=p.max_roll_deg, track_gauge_m=config.vehicle.geometry.track_gauge_m,
                            clusters=clusters, cache_dir=cache_directory(), selection=p.selection)


def adaptive_weights(config: RuntimeConfig, maps: bool) -> bool:
    """Whether the planner learns its weights ([planner] weight_mode); adaptive without maps is refused."""
    p = config.planner
    if p.kind != "primitives" or p.weight_mode == "fixed":
        return False
    if not maps:
        if p.weight_mode == "adaptive":
            raise ValueError("[planner] weight_mode = 'adaptive' needs the perception maps the network reads: "
                             "set [lidar] source = 'udp' (or weight_mode = 'fixed' / 'auto')")
        return False
    return True


def human_like_planner(config: RuntimeConfig, inner, log=None, threaded: bool | None = None):
    """The primitive planner ``inner`` behind the CNN-LSTM and the weight learner (paper §4): the model of
    ``[planner] model`` (a .pt: torch; a directory: onnxruntime; default: the shipped ONNX export), checked
    against the maps' grid — a model for another grid or other channels raises here, before anything moves.
    ``threaded``: the learner on its own thread (None: ``[planner.learner] threaded``); lockstep runs pass
    False, so a run replays the same weights."""
    from planning.human_like_planner import HumanLikePlanner
    from planning.prediction.streaming_predictor import StreamingPredictor
    from planning.weights.weight_learner import WeightLearner

    p = config.planner
    try:
        predictor = StreamingPredictor.from_path(p.model)
    except ValueError as exc:
        raise ValueError(f"[planner] model {exc}") from exc
    grid = GridGeometry.from_config(config.maps.grid)
    if tuple(predictor.config.map_shape) != tuple(grid.shape):
        raise ValueError(f"[planner] model {p.model or 'shipped'}: made for maps of {tuple(predictor.config.map_shape)} "
                         f"cells, [maps] gives {tuple(grid.shape)}")
    return HumanLikePlanner(inner, predictor, WeightLearner(learner_config(p), threaded=threaded), log=log)


def learner_config(p: PlannerConfig) -> WeightConfig:
    """``[planner.learner]``, with eq. 16 compared in time where the costs choose the speed (``selection =
    "costs"``) and the file does not name an ``alignment``: the speed is then something the weights change."""
    if p.selection == "costs" and "alignment" not in p.learner.model_fields_set:
        return p.learner.model_copy(update={"alignment": "time"})
    return p.learner


def shared_clusters(config: RuntimeConfig, route_xy_m):
    """The warmed-up behaviour clusters of the configured primitive planner, for several runs to share."""
    if config.planner.kind != "primitives":
        return None
    return build_planner(config, route_xy_m).clusters


def build_controller(config: RuntimeConfig, protocol, route_xy_m, frame: LocalUtmFrame, log=None, planner=None,
                     threaded: bool | None = None, nmea=None, authenticator=None) -> Controller:
    """The controller of ``config``. ``nmea``: an open NMEA source (``open_nmea_source``; the caller opens
    it — at start-up, where a port that cannot be opened stops the service — and closes it). ``protocol``:
    the vehicle's (``vehicle_protocol(config)``), or the built-in DBC for the built-in protocol.
    ``authenticator``: the SecOC verifier to use instead of the one ``[can] secoc_key_file`` makes (a HIL
    that holds its key in memory)."""
    v = config.vehicle
    cycle_s = CYCLE_NS / 1e9
    p = config.planner
    if planner is None:
        planner = build_planner(config, route_xy_m)
    imu_attitude, estimator_config = None, config.estimator
    if "ATTITUDE" not in as_protocol(protocol).provides:  # no INS: roll and pitch from the IMU's AHRS, no INS
        from vehicle.estimation.imu_attitude import ImuAttitude  # sensor to expect, the heading from GNSS

        imu_attitude = ImuAttitude(config.imu_attitude, sample_rate_hz=1e9 / CYCLE_NS)
        estimator_config = without_ins(estimator_config)
    tracker = TrajectoryTracker(config.tracker, v.geometry.track_gauge_m, v.limits)
    slot = PlannerSlot(planner, rate("planner").period_ns, threaded=p.threaded if threaded is None else threaded,
                       prepare=tracker.prepare)
    return Controller(
        protocol, StateEstimator(estimator_config, frame, v.geometry.track_gauge_m), slot, tracker,
        TrackSpeedRetimer(v.limits, cycle_s), SafetyGate(v.limits, cycle_s),
        ImmobilisationMonitor(config.safety.immobilisation, v.geometry.track_gauge_m),
        plan_stale_ns=plan_timeout_ns(config.safety.plan_timeout_periods), log=log,
        engage_when_ready=config.safety.engage_when_ready, cycle_ns=CYCLE_NS,
        input_timeout_periods=config.safety.input_timeout_periods, nmea=nmea, imu_attitude=imu_attitude,
        estop_silence=config.safety.estop_silence,
        authenticator=authenticator if authenticator is not None else secoc_authenticator(config, protocol))


def secoc_authenticator(config: RuntimeConfig, protocol):
    """The authenticated messages' verifier, where ``[can] secoc_key_file`` is set (can_dbc/secoc.py), resumed
    from ``[can] secoc_freshness_file``; None otherwise. The key file, the messages and the freshness state are
    refused here, naming what is wrong (``SecOcError``)."""
    c = config.can
    if c.secoc_key_file is None:
        return None
    from can_dbc.secoc import load_key, protocol_authenticator
    from vehicle.can_io.secoc_freshness import resume_configured

    protocol = as_protocol(protocol)
    authenticator = protocol_authenticator(protocol, load_key(c.secoc_key_file), c.secoc_messages)
    resume_configured(authenticator, c, protocol.cycle_ns)  # the freshness state file: refused here, by name
    return authenticator
