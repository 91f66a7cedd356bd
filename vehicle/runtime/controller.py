"""One 100 Hz cycle of the onboard controller: frames in, frames out (docs/design.md §3).

    rx frames -> RxValidator (CRC, counter, timeout; rejections counted) -> feedback -> estimator
    estimator -> planner slot (10 Hz) -> tracker -> ruckig retimer -> safety gate -> TRACK_SPEED_CMD
    every cycle a fresh TRACK_SPEED_CMD (the gate's output, new counter), every 5th a heartbeat
    operator requests (OPERATOR_REQUEST on CAN, the control socket) -> the gate, each answered

``Controller.step(frames, now_ns) -> list[can.Message]`` does no I/O of its own: the CAN bus, the
clock and the log are the caller's (the real-time loop, a lockstep test, a log replay), so the same
object runs onboard, in HIL and in tests.
"""

from __future__ import annotations

import math
from collections import Counter
from dataclasses import dataclass, field, replace

import can

from can_dbc.database import cycle_time_ns
from can_dbc.signal_routes import ProtocolEncoder
from can_dbc.values import ECU_COMMAND_TIMEOUT_NS, OperatorRequest, VehicleFault
from can_dbc.vehicle_protocol import ProtocolError, as_protocol
from foundation.rates import STALE_AFTER_PERIODS
from planning.planner import PlannerInputs
from vehicle.can_io.rx_validator import RxValidator
from vehicle.control.track_speed_retimer import TrackSpeedRetimer
from vehicle.control.trajectory_tracker import TrackerInputs, TrajectoryTracker
from vehicle.estimation import StateEstimator
from vehicle.gnss.estimator_feed import with_nmea
from vehicle.runtime import log_records
from vehicle.runtime.feedback import FEEDBACK_MESSAGES, REQUIRED_MESSAGES, FeedbackAssembler
from vehicle.runtime.operator_requests import CAN_SOURCE, OperatorRequests, PanelEdges, RequestTicket, outcome_of
from vehicle.runtime.planner_slot import PlannerSlot
from vehicle.runtime.stop_details import stale_inputs_detail, stale_plan_detail, unhealthy_estimator_detail
from vehicle.safety.gate import GateInputs, GateState, SafetyGate
from vehicle.safety.gate_types import DriveMode, GateFault
from vehicle.safety.immobilisation import ImmobilisationMonitor

BUS_SILENCE_NS = 500_000_000  # nothing valid at all for 0.5 s: the bus is lost (ESTOP)
ENGAGE_SETTLE_NS = 1_000_000_000  # auto-engage only after everything has been ready for 1 s


def required_feedback(provided) -> tuple[str, ...]:
    """The feedback messages whose freshness the gate requires on this vehicle: REQUIRED_MESSAGES, less ATTITUDE
    where the protocol has none (roll and pitch then come from the IMU: vehicle/estimation/imu_attitude.py)."""
    return tuple(n for n in REQUIRED_MESSAGES if n != "ATTITUDE" or n in provided)


def check_feedback_coverage(provided, nmea: bool) -> None:
    """Refuse a protocol that leaves the gate or the estimator blind: every required feedback message and the
    command must be mapped (ATTITUDE or else both IMU messages, for roll and pitch), and a GNSS fix must come
    from the map or from ``[nmea]``."""
    need = {"TRACK_SPEED_CMD": "the track speed command is what the controller sends",
            "VEHICLE_STATUS": "the gate needs the drive mode and the measured track speeds",
            "ESTOP": "the gate needs the e-stop state",
            "IMU_RATES": "the estimator needs the yaw rate", "IMU_ACCEL": "the estimator needs the IMU's accelerations",
            "ATTITUDE": "the gate needs roll and pitch to stop on a slope beyond the limits"}
    for name in (*required_feedback(provided), "TRACK_SPEED_CMD"):
        if name not in provided:
            raise ProtocolError(f"the signal map gives no {name}: {need.get(name, 'the controller needs it')}")
    if not nmea and not {"GNSS_LATITUDE", "GNSS_LONGITUDE"} <= set(provided):
        raise ProtocolError("no GNSS fix: map GNSS_LATITUDE and GNSS_LONGITUDE onto the vehicle's messages, or set "
                            "[nmea] for a receiver that speaks NMEA 0183")


@dataclass
class ControllerStats:
    cycles: int = 0
    frames_in: int = 0
    frames_out: int = 0
    states: Counter = field(default_factory=Counter)  # cycles spent in each gate state
    events: list = field(default_factory=list)  # (now_ns, name, detail), newest last (bounded)


class Controller:
    def __init__(self, db, estimator: StateEstimator, planner_slot: PlannerSlot, tracker: TrajectoryTracker,
                 retimer: TrackSpeedRetimer, gate: SafetyGate, immobilisation: ImmobilisationMonitor,
                 plan_stale_ns: int, log=None, engage_when_ready: bool = False, cycle_ns: int = 10_000_000,
                 input_timeout_periods: int = STALE_AFTER_PERIODS, nmea=None, imu_attitude=None,
                 estop_silence: str = "soft_stop", authenticator=None):
        """``input_timeout_periods``: a feedback message is stale once its last valid frame is older than
        this many of its DBC cycle times (``[safety] input_timeout_periods``). ``immobilisation`` judges the
        measured track speeds against the GNSS ground speed and the yaw rate (``[safety.immobilisation]``).
        ``nmea``: an NMEA receiver's source (vehicle/gnss/, ``[nmea]``) whose fixes and headings join the CAN
        inputs each cycle; None: GNSS from the CAN frames alone. ``db``: the vehicle's protocol
        (``VehicleProtocol``: its DBC through the signal map), or the built-in DBC for the built-in protocol;
        a protocol that lacks a message the gate needs is refused here (``ProtocolError``). ``imu_attitude``: the
        AHRS (``ImuAttitude``) that gives roll and pitch where the protocol has no ATTITUDE — required then.
        ``estop_silence``: "estop" stops at once when the ESTOP frame goes stale, as if the e-stop were pressed
        (``[safety] estop_silence``); "soft_stop" ramps down as for any stale input. ``authenticator``: the
        messages whose MAC must verify (can_dbc/secoc.py, ``[can] secoc_key_file``); None: none."""
        if estop_silence not in ("soft_stop", "estop"):
            raise ValueError(f"estop_silence must be 'soft_stop' or 'estop', got {estop_silence!r}")
        self.estop_silence = estop_silence
        self.protocol = protocol = as_protocol(db)
        check_feedback_coverage(protocol.provides, nmea is not None)
        self.encoder = ProtocolEncoder(protocol)
        self.rx = RxValidator(protocol, [n for n in FEEDBACK_MESSAGES if n in protocol.provides],
                              timeout_cycles=input_timeout_periods, authenticator=authenticator)
        self._gnss_velocity = "GNSS_VELOCITY" in protocol.provides
        self._required = required_feedback(protocol.provides)
        if "ATTITUDE" not in protocol.provides and imu_attitude is None:
            raise ProtocolError("the signal map gives no ATTITUDE: roll and pitch must come from the IMU's AHRS "
                                "(build_controller makes one; pass imu_attitude=)")
        self.feedback = FeedbackAssembler(imu_attitude if "ATTITUDE" not in protocol.provides else None)
        self.nmea = nmea
        self.estimator, self.planner, self.tracker = estimator, planner_slot, tracker
        self.retimer, self.gate, self.immobilisation = retimer, gate, immobilisation
        self.plan_stale_ns = plan_stale_ns
        self.log = log
        self.engage_when_ready = engage_when_ready
        self.engage_request = False  # an engage held high while wanted (lockstep tests and tools)
        self.operator_requests = OperatorRequests()  # the control socket's requests (other threads post)
        self._panel = PanelEdges()  # the operator panel's button changes (OPERATOR_REQUEST frames)
        self._auto_engage_used = False
        self._ready_since_ns: int | None = None
        self.cycle_ns = cycle_ns
        self._heartbeat_every = max(1, cycle_time_ns(protocol.controller_db, "CONTROLLER_HEARTBEAT") // cycle_ns)
        self._heartbeat = "CONTROLLER_HEARTBEAT" in protocol.provides
        self.stats = ControllerStats()
        self.last_valid_rx_ns: int | None = None
        self.loop_overruns = 0
        self.estimate = None
        self.gate_output = None
        self._last_step_ns: int | None = None

    def step(self, frames: list[can.Message], now_ns: int) -> list[can.Message]:
        """One cycle: ``frames`` received since the last, at ``now_ns``; the frames to send. Its log records
        (the frames, the decoded messages, estimate, setpoints, gate) go to the log as one batch, built on
        the log's writer thread (vehicle/logging/record_batch.py) — sent even when the cycle fails."""
        if self.log is None:
            return self._step(frames, now_ns, None)
        batch = self.log.batch()
        try:
            return self._step(frames, now_ns, batch)
        finally:
            batch.send()

    def _step(self, frames: list[can.Message], now_ns: int, log) -> list[can.Message]:
        st = self.stats
        tickets: list[RequestTicket] = []
        for msg in frames:
            st.frames_in += 1
            if log is not None:
                log.write_can_frame(msg, "rx", now_ns)
            result = self.rx.accept(msg, now_ns)
            if not result.ok:
                continue
            self.last_valid_rx_ns = now_ns
            counter = result.counter
            for name, signals in result.messages:
                if name == "OPERATOR_REQUEST":
                    made = self._panel.step(signals["REQUEST"])
                    if made is not None:
                        tickets.append(RequestTicket(made, CAN_SOURCE))
                else:
                    self.feedback.add(name, signals, counter, now_ns)
                if log is not None:
                    log.write_decoded(name, signals, counter, now_ns)
        inputs = self.feedback.take()
        if self.nmea is not None:
            inputs = with_nmea(inputs, self.nmea.poll(now_ns))
        est = self.estimator.step(inputs, now_ns)
        self.estimate = est
        if est.initialised:
            rep = self.feedback.report
            self.planner.offer(PlannerInputs(est.x_m, est.y_m, est.yaw_rad, est.speed_mps, rep.roll_rad, rep.pitch_rad,
                                             est.yaw_rate_radps), now_ns)
        latest = self.planner.latest()
        plan = latest[0] if latest is not None else None
        plan_fresh = latest is not None and now_ns - latest[1] <= self.plan_stale_ns
        if plan is not None and est.initialised:
            track = self.tracker.step(TrackerInputs(plan, est.x_m, est.y_m, est.yaw_rad, est.speed_mps), now_ns)
            want = (track.left_mps, track.right_mps) if track.ok else (0.0, 0.0)
            plan_fresh = plan_fresh and track.ok
        else:
            track, want = None, (0.0, 0.0)
        retimed = self.retimer.step(*want)
        report = self.feedback.report
        ahrs = self.feedback.imu_attitude
        inputs_valid = all(self.rx.is_fresh(name, now_ns) for name in self._required) and (
            ahrs is None or ahrs.settled)
        bus_alive = self.last_valid_rx_ns is not None and now_ns - self.last_valid_rx_ns <= BUS_SILENCE_NS
        ready = (inputs_valid and est.healthy and not est.degraded and plan_fresh and report.drive_mode == 1)
        engage = self.engage_request
        status_fresh = self.rx.is_fresh("VEHICLE_STATUS", now_ns)  # stale track speeds judge nothing
        stuck = self.immobilisation.step(
            report.left_speed_mps if status_fresh else None, report.right_speed_mps if status_fresh else None,
            report.gnss_ground_speed_mps if self._gnss_velocity and self.rx.is_fresh("GNSS_VELOCITY", now_ns) else None,
            est.yaw_rate_radps if est.initialised else None, now_ns)
        self._ready_since_ns = (self._ready_since_ns if self._ready_since_ns is not None else now_ns) if ready else None
        if (self.engage_when_ready and not self._auto_engage_used and self._ready_since_ns is not None
                and now_ns - self._ready_since_ns >= ENGAGE_SETTLE_NS):
            engage, self._auto_engage_used = True, True  # one rising edge per process start, never again
        vehicle_faults, fault_detail = self._vehicle_faults(report.vehicle_faults, now_ns)
        tickets += self.operator_requests.take()
        asked = {t.kind for t in tickets}
        if OperatorRequest.RESET_ESTOP in asked:  # the operator acknowledges a second sender seen on the bus
            self.rx.clear_integrity()
        integrity = self.rx.integrity_faults()
        before = self.gate.state
        out = self.gate.step(GateInputs(
            drive_mode=report.drive_mode if report.drive_mode is not None else 0, inputs_valid=inputs_valid,
            estimator_healthy=bool(est.healthy), estimator_degraded=bool(est.degraded), plan_fresh=plan_fresh,
            estop_active=report.estop_active, bus_alive=bus_alive or self.last_valid_rx_ns is None,
            estop_silence=self._estop_silence(now_ns),
            engage_request=engage or OperatorRequest.ENGAGE in asked,
            disengage_request=OperatorRequest.DISENGAGE in asked, estop_reset_request=OperatorRequest.RESET_ESTOP in asked,
            requested_left_mps=retimed.left_mps, requested_right_mps=retimed.right_mps,
            roll_rad=report.roll_rad, pitch_rad=report.pitch_rad,
            immobilised=stuck.immobilised, immobilised_detail=stuck.detail, vehicle_faults=vehicle_faults,
            inputs_detail="" if inputs_valid else stale_inputs_detail(self.rx, self._required, now_ns, ahrs),
            plan_detail="" if plan_fresh else stale_plan_detail(
                latest[1] if latest is not None else None, self.plan_stale_ns,
                track.reason if track is not None and not track.ok else None, now_ns),
            estimator_detail=unhealthy_estimator_detail(est, self.estimator.config), vehicle_fault_detail=fault_detail,
            bus_integrity="; ".join(integrity.values()) if integrity else ""),
            now_ns)
        if tickets:
            out = replace(out, events=self._answer(tickets, before, out))
        self.gate_output = out
        if out.state == GateState.ENGAGED:  # engaged by anyone: the auto-engage's one engagement is taken
            self._auto_engage_used = True  # (never again after a stop, [safety] engage_when_ready)
        else:  # resume from what the gate actually sends
            self.retimer.reset(out.left_mps, out.right_mps)
        st.states[out.state.name] += 1
        for name, detail in out.events:
            st.events.append((now_ns, name, detail))
            del st.events[:-1000]
        tx = self.encoder.encode("TRACK_SPEED_CMD", {"LEFT_SPEED_CMD": _finite(out.left_mps),
                                                     "RIGHT_SPEED_CMD": _finite(out.right_mps),
                                                     "ENABLE": int(bool(out.enable))}, timestamp_s=now_ns / 1e9)
        if self._heartbeat and st.cycles % self._heartbeat_every == 0:
            tx += self.encoder.encode("CONTROLLER_HEARTBEAT", {
                "GATE_STATE": int(out.state), "FAULTS": int(out.faults) & 0xFFFF,
                "LOOP_OVERRUNS": min(255, self.loop_overruns)}, timestamp_s=now_ns / 1e9)
        st.cycles += 1
        st.frames_out += len(tx)
        if log is not None:
            log_records.write_cycle(log, now_ns, est, out, want, retimed, track, inputs.gnss)
            for msg in tx:
                log.write_can_frame(msg, "tx", now_ns)
        return tx

    def stop_frames(self) -> list[can.Message]:
        """An inactive command (ENABLE 0, zero speeds) in the vehicle's frames: sent on the way out, so the ECU
        stops at once rather than after its command timeout."""
        return self.encoder.encode("TRACK_SPEED_CMD", {"LEFT_SPEED_CMD": 0.0, "RIGHT_SPEED_CMD": 0.0, "ENABLE": 0})

    def status(self) -> dict:
        """What an operator asks before pressing a button (``offroad ctl status``): the gate's state and the
        conditions that would refuse an engage now, the estimator, the drive mode, the last events. Read from
        another thread: each field is one attribute read of the loop's last cycle."""
        out, est = self.gate_output, self.estimate
        faults = GateFault(out.faults) if out is not None else GateFault(0)
        mode = self.feedback.report.drive_mode
        return {"gate_state": self.gate.state.name, "faults": [f.name for f in GateFault if f & faults],
                "drive_mode": DriveMode(mode).name if mode in (0, 1, 2) else None,
                "estimator": None if est is None else {"initialised": bool(est.initialised),
                                                       "healthy": bool(est.healthy), "degraded": bool(est.degraded)},
                "cycles": self.stats.cycles, "plans": self.planner.plans,
                "events": [{"t_ns": t, "name": n, "detail": d} for t, n, d in self.stats.events[-10:]]}

    def _answer(self, tickets: list[RequestTicket], before: GateState, out) -> list[tuple[str, str]]:
        """Resolve each request's ticket with what the gate did; the requests and their outcomes around the
        gate's own events, for /safety/events."""
        asked = [("operator_request", f"{t.kind.name} from {t.source}") for t in tickets]
        answers = []
        for t in tickets:
            accepted, words = outcome_of(t, before, out)
            t.resolve(accepted, words)
            answers.append(("operator_request_" + ("accepted" if accepted else "refused"), f"{t.kind.name}: {words}"))
        return asked + list(out.events) + answers

    def _estop_silence(self, now_ns: int) -> str:
        """Under ``estop_silence = "estop"``, why the e-stop unit counts as pressed: its ESTOP frame stale (the
        words); "" while it is fresh, before its first frame (the bus coming up), and under "soft_stop"."""
        if self.estop_silence != "estop" or self.rx.is_fresh("ESTOP", now_ns):
            return ""
        age = self.rx.age_ns("ESTOP", now_ns)
        if age is None:
            return ""
        return f"e-stop unit silent: ESTOP {age / 1e6:.0f} ms old (limit {self.rx.timeout_ns['ESTOP'] / 1e6:.0f} ms)"

    def _vehicle_faults(self, reported: int, now_ns: int) -> tuple[int, str]:
        """The ECU's VEHICLE_FAULTS, with COMMAND_TIMEOUT added where this cycle came more than the ECU's
        command timeout after the last (a stalled process or host: the ECU has zeroed its targets, whether or
        not a VEHICLE_STATUS saying so has been read yet), and the words for it."""
        gap_ns = 0 if self._last_step_ns is None else now_ns - self._last_step_ns
        self._last_step_ns = now_ns
        if gap_ns <= ECU_COMMAND_TIMEOUT_NS or reported & VehicleFault.COMMAND_TIMEOUT:
            return reported, ""
        return reported | int(VehicleFault.COMMAND_TIMEOUT), (
            f"inferred: this cycle came {gap_ns / 1e6:.0f} ms after the last, the ECU's command timeout is "
            f"{ECU_COMMAND_TIMEOUT_NS / 1e6:.0f} ms")


def _finite(v: float) -> float:
    return float(v) if math.isfinite(v) else 0.0
