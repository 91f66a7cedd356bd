"""Reliability of the whole chain, controller <-> CAN (virtual bus) <-> simulated vehicle, each a figure.

Limits (VehicleLimits defaults): a_max = 1.5 m/s², j_max = 5 m/s³, control cycle dt = 10 ms, so a
command may change by at most a_max·dt = 0.015 m/s per cycle.
"""

from __future__ import annotations

import numpy as np
import pytest

from lab.harness.lockstep_run import Run, first
from sim_bridge.sim_config import GnssConfig, GnssJump, GnssOutage

A_MAX, J_MAX, DT = 1.5, 5.0, 0.01


@pytest.fixture
def run_factory():
    runs = []

    def make(**kw):
        r = Run(**kw)
        runs.append(r)
        return r

    yield make
    for r in runs:
        r.close()


def test_engages_once_ready_and_drives_the_route(run_factory):
    r = run_factory()
    r.run(12.0)
    engaged = first(r.trace, lambda row: row["state"] == "ENGAGED")
    assert engaged is not None and engaged["t_ns"] == 1_000_000_000  # ready from t = 0, engage after 1 s settled
    moved = np.hypot(*(r.trace[-1]["truth_xy"] - r.trace[0]["truth_xy"]))
    # 11 s engaged: 0.8 m/s² to 5 m/s (6.25 s, 15.6 m) then ~4.75 s at 5 m/s (23.8 m) ≈ 39 m, minus the lag
    assert moved > 30.0
    err = [np.hypot(*(row["est_xy"] - row["truth_xy"])) for row in r.trace[100:]]
    assert np.median(err) < 0.2 and max(err) < 0.5  # GNSS antenna above the body centre: roll/pitch lever
    assert sum(r.controller.rx.rejections.values()) == 0 and r.vehicle.ecu.state.command_timeouts == 0


def test_corrupted_repeated_and_skipped_feedback_is_rejected_counted_never_used(run_factory):
    r = run_factory()
    injected = {"bad_crc": 0, "repeated": 0, "dropped": 0}
    seen = {"n": 0}
    previous_imu = {}

    def tamper(msg, now_ns):
        name = {0x200: "VEHICLE_STATUS", 0x210: "IMU_RATES", 0x220: "ATTITUDE"}.get(msg.arbitration_id)
        if name is None or now_ns < 2_000_000_000:
            return msg
        seen["n"] += 1
        if name == "VEHICLE_STATUS" and seen["n"] % 7 == 0:  # the left track's speed ± 16.384 m/s, CRC left stale
            # one bit of the speed's high byte: a burst of ≤ 8 bits, which CRC-8 always detects (a stale CRC
            # over a 16-bit change of the speed passes 1 time in 256; 2 of 43 such frames did in one run)
            data = bytearray(msg.data)
            data[3] ^= 0x40
            injected["bad_crc"] += 1
            return type(msg)(arbitration_id=msg.arbitration_id, data=bytes(data), is_extended_id=False,
                             timestamp=msg.timestamp)
        if name == "IMU_RATES":
            if seen["n"] % 11 == 0 and "last" in previous_imu:
                injected["repeated"] += 1
                return previous_imu["last"]  # the previous frame again: same counter
            previous_imu["last"] = msg
        if name == "ATTITUDE" and seen["n"] % 13 == 0:
            injected["dropped"] += 1
            return None  # lost: the next ATTITUDE frame skips a counter value
        return msg

    r.hil.feedback_filter = tamper
    speeds = []
    r.run(8.0, lambda run, hil: speeds.append(run.controller.feedback.report.left_speed_mps))
    rej = r.controller.rx.rejections
    assert injected["bad_crc"] > 10 and injected["repeated"] > 10 and injected["dropped"] > 10
    assert rej[("VEHICLE_STATUS", "BAD_CRC")] == injected["bad_crc"]
    assert rej[("IMU_RATES", "REPEATED_COUNTER")] == injected["repeated"]
    # a lost frame costs itself alone: counted, the next one accepted (step 2 ≤ max_delta 3)
    assert rej[("ATTITUDE", "SKIPPED_COUNTER")] == 0 and r.controller.rx.lost_frames["ATTITUDE"] == injected["dropped"]
    assert r.controller.rx.integrity_faults() == {}  # 1 in 7, 11 or 13 rejected: under 10 of 50
    assert max(speeds) < 6.0  # the corrupted ≥ 11 m/s never reached the controller (cruise is 5 m/s)
    assert sum(row["state"] == "ENGAGED" for row in r.trace) > 0.85 * len(r.trace)  # single losses: no stop


def test_silent_feedback_soft_stops_within_the_limits(run_factory):
    r = run_factory()
    r.run(9.0)
    assert r.trace[-1]["state"] == "ENGAGED"
    v0 = max(abs(r.trace[-1]["left"]), abs(r.trace[-1]["right"]))
    assert v0 > 4.0
    silenced_ns = r.hil.now_ns
    r.hil.feedback_filter = lambda msg, now: None if msg.arbitration_id == 0x200 else msg  # VEHICLE_STATUS
    r.run(6.0)
    after = [row for row in r.trace if row["t_ns"] >= silenced_ns]
    stop = first(after, lambda row: row["state"] == "SOFT_STOP")
    # Stale after 3 cycle times of 20 ms = 60 ms without a valid frame (+ one 10 ms cycle).
    assert stop is not None and stop["t_ns"] - silenced_ns <= 70_000_000
    reason = _stop_reason(r)
    assert "inputs stale or invalid (VEHICLE_STATUS" in reason and "(limit 60 ms)" in reason, reason
    # VEHICLE_STATUS carries the track speeds: the estimator's odometry (timeout 3 × 20 ms) goes stale with
    # it, the IMU and the attitude (their own frames) do not.
    assert reason.endswith("estimator unhealthy (stale: odometry)"), reason
    zero = first(after, lambda row: row["left"] == 0.0 and row["right"] == 0.0)
    k = r.trace.index(stop)
    a0 = max(0.0, max((r.trace[k - 1][s] - r.trace[k - 2][s]) / DT for s in ("left", "right")))
    # Time-optimal jerk-limited stop from (v0, a0): jerk a0 -> −a_max, hold −a_max, jerk back to 0:
    # T = v0/a + a/j + a0/j + a0²/(2 j a)  (a0 = 0: v0/a_max + a_max/j_max), plus one cycle.
    bound = v0 / A_MAX + A_MAX / J_MAX + a0 / J_MAX + a0 ** 2 / (2 * J_MAX * A_MAX) + DT
    assert (zero["t_ns"] - stop["t_ns"]) / 1e9 <= bound
    cmds = np.array([[row["left"], row["right"]] for row in after])
    assert np.max(np.abs(np.diff(cmds, axis=0))) <= A_MAX * DT + 1e-9  # never a step above a_max·dt
    assert r.trace[-1]["state"] == "DISENGAGED"  # and it stays down: no automatic re-engage


def _stop_reason(r) -> str:
    return next(d for _, name, d in r.controller.stats.events if name == "transition" and "-> SOFT_STOP" in d)


def test_a_bench_input_timeout_of_10_periods_stops_after_200_ms(run_factory):
    # [safety] input_timeout_periods = 10 (the bench profile, docs/hil.md): VEHICLE_STATUS (20 ms cycle)
    # is stale only after 10 × 20 = 200 ms without a valid frame, against 60 ms by default.
    from vehicle.runtime.runtime_config import SafetyConfig

    r = run_factory(safety=SafetyConfig(engage_when_ready=True, input_timeout_periods=10))
    assert r.controller.rx.timeout_ns["VEHICLE_STATUS"] == 200_000_000 and r.controller.rx.timeout_ns["IMU_RATES"] == 100_000_000
    assert r.controller.estimator.config.odometry_timeout_s == pytest.approx(0.2)  # follows: 10 × 20 ms
    r.run(9.0)
    assert r.trace[-1]["state"] == "ENGAGED"
    silenced_ns = r.hil.now_ns
    r.hil.feedback_filter = lambda msg, now: None if msg.arbitration_id == 0x200 else msg
    r.run(1.0)
    after = [row for row in r.trace if row["t_ns"] >= silenced_ns]
    stop = first(after, lambda row: row["state"] == "SOFT_STOP")
    # Last frame at most one 20 ms cycle before the silence: stale 190–210 ms after it (+ one 10 ms cycle).
    assert stop is not None and 180_000_000 <= stop["t_ns"] - silenced_ns <= 220_000_000, stop
    assert "(limit 200 ms)" in _stop_reason(r)


def test_a_vehicle_held_fast_while_its_tracks_drive_is_stopped_as_immobilised(run_factory):
    # The hull pinned to the ground at 0.5 s, before the engage at 1 s (a vehicle high-centred or dug in):
    # the tracks follow the plan's 0.8 m/s² start while GNSS reads a standing vehicle.
    r = run_factory()
    r.run(0.5)
    c, body = r.vehicle.world.client, r.vehicle.world.vehicle.body
    position, orientation = c.getBasePositionAndOrientation(body)
    c.createConstraint(body, -1, -1, -1, c.JOINT_FIXED, [0, 0, 0], [0, 0, 0], position,
                       childFrameOrientation=orientation)
    r.run(6.5)
    driving = first(r.trace, lambda row: min(row["left"], row["right"]) >= 0.3)  # commanded ≥ 0.3 m/s
    stop = first(r.trace, lambda row: row["state"] == "SOFT_STOP")
    assert driving is not None and stop is not None
    # immobilised 3.0 s after the measured tracks reach 0.3 m/s: they lag the command by the drive's
    # lag and odometry's 20 ms cycle, so 3.0–3.4 s after the command does
    assert 3.0 <= (stop["t_ns"] - driving["t_ns"]) / 1e9 <= 3.4, (driving["t_ns"], stop["t_ns"])
    reason = _stop_reason(r)
    assert reason.startswith("ENGAGED -> SOFT_STOP: immobilised (tracks at ") and "for 3.0 s" in reason, reason
    assert r.controller.immobilisation.immobilisations == 1
    assert r.trace[-1]["state"] == "DISENGAGED"  # stopped and left there: an operator must look
    assert np.hypot(*(r.trace[-1]["truth_xy"] - r.trace[0]["truth_xy"])) < 0.01  # it never moved


def test_a_vehicle_stopped_dead_at_speed_keeps_its_estimate_and_is_stopped_as_immobilised(run_factory):
    # The hull pinned at 6 s, at 4.7 m/s: the tracks keep turning at ~5 m/s. The estimator's odometry says
    # 5 m/s, GNSS a standing vehicle; it re-aligns its speed to GNSS (slip, docs/estimation.md) instead of
    # gating GNSS out until it is unhealthy (before: `estimator unhealthy (no GNSS fix accepted for 1 s)` at
    # 7.01 s, the estimate 11 m ahead of the vehicle when it stopped), and the immobilisation guard stops it.
    r = run_factory()
    r.run(6.0)
    c, body = r.vehicle.world.client, r.vehicle.world.vehicle.body
    position, orientation = c.getBasePositionAndOrientation(body)
    assert np.linalg.norm(c.getBaseVelocity(body)[0]) > 4.0
    c.createConstraint(body, -1, -1, -1, c.JOINT_FIXED, [0, 0, 0], [0, 0, 0], position,
                       childFrameOrientation=orientation)
    pinned = len(r.trace)
    r.run(5.0)
    est = r.controller.estimate
    assert est.speed_realignments == 1 and est.gnss_reinitialisations == 1
    # the pin springs the hull back ~0.3 m within 0.5 s, so the GNSS velocities agree for the 0.3 s the
    # rule asks only from ~6.5 s: the estimate is back on the vehicle within 1 s of the pin, and stays
    err = [np.hypot(*(row["est_xy"] - row["truth_xy"])) for row in r.trace[pinned + 100:]]
    assert max(err) < 0.1, max(err)
    reason = _stop_reason(r)
    assert reason.startswith("ENGAGED -> SOFT_STOP: immobilised (tracks at ") and "for 3.0 s" in reason, reason
    stop = first(r.trace, lambda row: row["state"] == "SOFT_STOP")
    # immobilised after 3.0 s of tracks ≥ 0.3 m/s with the vehicle at ≤ 20 % of them: GNSS ground speed
    # falls below 20 % of 4.8 m/s once the bounce is over (~6.5 s), so 3.0 … 4.0 s after the pin
    assert 3.0 <= (stop["t_ns"] - 6_000_000_000) / 1e9 <= 4.0, stop["t_ns"]
    assert not any("estimator unhealthy" in d for _, name, d in r.controller.stats.events if name == "transition")


def test_planner_stall_of_300_ms_soft_stops(run_factory):
    from planning.route.reference_planner import RouteTrajectoryPlanner

    class StallingPlanner(RouteTrajectoryPlanner):
        stall_after_ns = 6_000_000_000

        def plan(self, inputs, now_ns):
            return None if now_ns >= self.stall_after_ns else super().plan(inputs, now_ns)

    r = run_factory()
    r.controller.planner.planner = StallingPlanner(r.scenario.route_xy_m)
    r.run(8.0)
    stop = first(r.trace, lambda row: row["state"] == "SOFT_STOP")
    # Last plan at 5.9 s (10 Hz); stale when older than 3 periods = 300 ms: first stale cycle 6.21 s.
    assert stop is not None and stop["t_ns"] == 6_210_000_000
    # The reason says it is the planner that fell behind: 6.21 − 5.9 = 310 ms against 300 ms (and the
    # tracker, holding the same trajectory, refuses it for the same age).
    reason = _stop_reason(r)
    assert reason == ("ENGAGED -> SOFT_STOP: plan stale (newest plan 310 ms old (limit 300 ms); "
                      "tracker: stale trajectory: stamped 0.310 s ago (limit 0.3 s))"), reason


def test_a_bench_plan_timeout_of_10_periods_stops_a_stalled_planner_after_1_s(run_factory):
    from planning.route.reference_planner import RouteTrajectoryPlanner
    from vehicle.runtime.runtime_config import SafetyConfig

    class StallingPlanner(RouteTrajectoryPlanner):
        def plan(self, inputs, now_ns):
            return None if now_ns >= 6_000_000_000 else super().plan(inputs, now_ns)

    # [safety] plan_timeout_periods = 10 (the bench profile, docs/hil.md); the tracker's max_plan_age_s follows
    r = run_factory(safety=SafetyConfig(engage_when_ready=True, plan_timeout_periods=10))
    r.controller.planner.planner = StallingPlanner(r.scenario.route_xy_m)
    r.run(8.0)
    stop = first(r.trace, lambda row: row["state"] == "SOFT_STOP")
    # Last plan at 5.9 s; stale when older than 10 × 100 ms = 1 s: first stale cycle 5.9 + 1.0 + 0.01 = 6.91 s,
    # 700 ms later than the default's 6.21 s (test_planner_stall_of_300_ms_soft_stops).
    assert stop is not None and stop["t_ns"] == 6_910_000_000
    assert _stop_reason(r).startswith("ENGAGED -> SOFT_STOP: plan stale (newest plan 1010 ms old (limit 1000 ms)")


def test_estop_zeroes_the_command_on_the_next_cycle(run_factory):
    r = run_factory()
    r.hil.keep_sent = True
    r.run(6.0)
    assert r.trace[-1]["state"] == "ENGAGED" and r.trace[-1]["left"] > 1.0
    r.vehicle.estop_active = True
    pressed_ns = r.hil.now_ns
    r.run(0.2)
    after = [row for row in r.trace if row["t_ns"] >= pressed_ns]
    # The ESTOP frame goes out on its 50 ms schedule; the cycle that receives it sends zero, enable 0.
    estop = first(after, lambda row: row["state"] == "ESTOP")
    assert estop is not None and estop["t_ns"] - pressed_ns <= 50_000_000
    assert estop["left"] == 0.0 and estop["right"] == 0.0 and estop["enable"] is False
    before = [row for row in after if row["t_ns"] < estop["t_ns"]]
    assert all(row["state"] == "ENGAGED" for row in before)  # no cycle in between sent anything else


def test_frozen_controller_lets_the_ecu_stop_within_100_ms(run_factory):
    r = run_factory()
    r.run(6.0)
    r.hil.controller_frozen = True  # the controller process hangs: no more commands
    r.run(4.0)
    events = r.vehicle.ecu.state.timeout_events
    assert len(events) == 1
    last_cmd_ns, zeroed_ns = events[0]
    assert zeroed_ns - last_cmd_ns <= 100_000_000 + 10_000_000  # the 100 ms timeout, checked each 10 ms
    # Targets zero from then on; the drives brake at their 1.5 m/s² limit: 5 m/s -> 0 in ~3.3 s (+ 0.15 s lag).
    assert r.vehicle.applied_targets == (0.0, 0.0) and r.trace[-1]["speed"] < 0.2



@pytest.mark.parametrize("frames", ["waiting", "lost"])
def test_a_controller_that_resumes_after_a_freeze_zeroes_at_once(run_factory, frames):
    r = run_factory()
    r.run(6.0)  # the controller's last cycle before the freeze at 5.99 s
    v0 = r.trace[-1]["left"]
    assert r.trace[-1]["state"] == "ENGAGED" and v0 > 3.0
    resume = {"ns": None}
    if frames == "lost":  # nothing the vehicle sends during the freeze reaches the controller, nor the
        # VEHICLE_STATUS of its first cycle after it (which would say COMMAND_TIMEOUT itself)
        r.hil.feedback_filter = lambda msg, now_ns: None if r.hil.controller_frozen or (
            msg.arbitration_id == 0x200 and now_ns == resume["ns"]) else msg
    r.hil.controller_frozen = True  # hangs for 1.5 s (SIGSTOP), then runs on
    r.run(1.5)
    resumed_ns = resume["ns"] = r.hil.now_ns
    r.hil.controller_frozen = False
    r.run(2.0)
    after = [row for row in r.trace if row["t_ns"] >= resumed_ns]
    # The ECU zeroed its targets 100 ms into the freeze and brakes. Its first cycle after it: ESTOP at once,
    # zero with enable off — not a soft stop's ramp down from the 1.5 s-old setpoint v0, which would first
    # drive the braking vehicle back up to it.
    assert (after[0]["state"], after[0]["left"], after[0]["right"], after[0]["enable"]) == ("ESTOP", 0.0, 0.0, False)
    reason = next(d for t, n, d in r.controller.stats.events if n == "transition" and t == resumed_ns)
    if frames == "waiting":  # it reads the VEHICLE_STATUS frames that say COMMAND_TIMEOUT
        assert reason == "ENGAGED -> ESTOP: vehicle fault COMMAND_TIMEOUT", reason
    else:  # none arrived: it knows from its own clock — 7.50 − 5.99 = 1.51 s since its last cycle > 100 ms. The
        # IMU frames of that cycle are valid: after 1.5 s of silence each starts its stream again (the counters
        # may have wrapped any number of times), so the bus is alive
        assert reason == ("ENGAGED -> ESTOP: vehicle fault COMMAND_TIMEOUT (inferred: this cycle came "
                          "1510 ms after the last, the ECU's command timeout is 100 ms)"), reason
    # That zero command is valid, so the ECU clears the fault, and its next VEHICLE_STATUS (20 ms cycle) says so
    # within 3 cycles: the ESTOP, entered while driving, holds until an operator resets it
    assert all(row["state"] == "ESTOP" for row in after)
    assert max(max(row["left"], row["right"]) for row in after) == 0.0
    cleared = [t for t, n, _ in r.controller.stats.events if n == "estop_reset_needed"]
    assert len(cleared) == 1 and cleared[0] - resumed_ns <= 3 * 10_000_000
    from can_dbc.values import OperatorRequest

    ticket = r.controller.operator_requests.post(OperatorRequest.RESET_ESTOP)
    r.run(0.5)
    assert ticket.accepted and ticket.outcome == "e-stop reset: DISENGAGED"
    assert r.trace[-1]["state"] == "DISENGAGED"  # and never engaged again without a new request


def test_gnss_outage_of_5_s_dead_reckons_within_1_m_and_flags_degraded(run_factory):
    r = run_factory(gnss=GnssConfig(outages=[GnssOutage(start_s=8.0, duration_s=5.0)]))
    r.run(13.0)
    err_end = np.hypot(*(r.trace[-1]["est_xy"] - r.trace[-1]["truth_xy"]))
    assert err_end < 1.0
    degraded = [row for row in r.trace if row["degraded"]]
    assert degraded and degraded[0]["t_ns"] <= 9_000_000_000 + 10_000_000  # 1 s without a fix
    assert first(r.trace, lambda row: row["state"] == "SOFT_STOP")["t_ns"] == degraded[0]["t_ns"]
    r.run(2.0)
    assert not r.trace[-1]["degraded"]  # fixes accepted again


def test_one_20_m_gnss_jump_is_rejected_and_the_estimate_moves_less_than_0_2_m(run_factory):
    r = run_factory(gnss=GnssConfig(jumps=[GnssJump(start_s=8.0, duration_s=0.1, east_m=20.0)]))
    r.run(10.0)
    est = r.controller.estimate
    assert est.gnss_rejected >= 1
    window = [row for row in r.trace if 7_900_000_000 <= row["t_ns"] <= 9_000_000_000]
    worst = max(np.hypot(*(row["est_xy"] - row["truth_xy"])) for row in window)
    assert worst < 0.2
    assert all(row["state"] == "ENGAGED" for row in window)
