"""A second node forging a safety message, in the lockstep HIL: it answers each genuine ESTOP frame with one
of its own — the genuine counter + 1, ESTOP_ACTIVE 0, a valid CRC — as an attacker (or a misconfigured node)
on an unauthenticated bus would. A receiver that checked the sequence alone took every forged frame as the
next one and rejected the genuine frames as repeats, silently: the e-stop was suppressed. The validator
(vehicle/can_io/rx_validator.py) now sees what one sender cannot produce and the gate e-stops, naming it."""

from __future__ import annotations

import pytest

from lab.harness.lockstep_run import Run
from sim_bridge.forging_node import ForgingNode

ESTOP_CYCLE_S = 0.05


@pytest.fixture
def forged_run():
    r = Run()
    forger = ForgingNode(r.db, r.hil.controller_bus.channel_id, "ESTOP", {"ESTOP_ACTIVE": 0, "ESTOP_SOURCE": 0})
    r.hil.nodes.append(forger)
    r.run(5.0)
    assert r.trace[-1]["state"] == "ENGAGED" and r.trace[-1]["speed"] > 2.0
    yield r, forger
    forger.close()
    r.close()


def _transitions(r: Run) -> list[tuple[int, str]]:
    return [(t, d) for t, n, d in r.controller.stats.events if n == "transition"]


def test_a_forger_suppressing_an_estop_is_a_second_sender_and_the_gate_estops_at_once(forged_run):
    r, forger = forged_run
    start = r.hil.now_ns
    r.vehicle.ecu.estop_in_drive_mode = False  # an e-stop radio only the controller hears: its ESTOP frame alone
    forger.active = True
    r.vehicle.estop_active = True  # the operator's e-stop, the forger answering each of its frames with "inactive"
    r.run(1.0)
    # the first genuine frame after a forged one carries the forged frame's counter with other bytes (active):
    # no single sender does that. Within one ESTOP cycle (50 ms) and the controller's next 10 ms cycle
    t, reason = next((t, d) for t, d in _transitions(r) if t >= start)
    assert reason.startswith("ENGAGED -> ESTOP: ") and "CAN integrity: ESTOP: counter" in reason, reason
    assert "a second sender on its id" in reason
    assert (t - start) / 1e9 <= ESTOP_CYCLE_S + 0.01 + 1e-9
    assert r.controller.rx.rejections[("ESTOP", "TWO_SENDERS")] >= 1 and forger.forged >= 19  # 1 s / 50 ms = 20
    assert r.trace[-1]["state"] == "ESTOP" and r.trace[-1]["left"] == r.trace[-1]["right"] == 0.0


def test_a_forger_repeating_the_genuine_content_is_caught_by_the_rejection_rate(forged_run):
    r, forger = forged_run
    start = r.hil.now_ns
    forger.active = True  # the e-stop stays inactive: forged and genuine frames carry the same bytes
    r.run(1.5)
    rx = r.controller.rx
    # each forged frame is taken as the next (counter + 1) and each genuine one after it, byte for byte the
    # same, rejected as a repeat: every second ESTOP frame. 10 rejections of the last 50 frames: a fault once
    # 10 genuine frames were rejected, 10 × 50 ms = 0.5 s after the forger began
    t, reason = next((t, d) for t, d in _transitions(r) if t >= start)
    assert reason.startswith("ENGAGED -> ESTOP: ") and "CAN integrity: ESTOP: 10 of its last 50 frames rejected" \
        in reason, reason
    assert 0.45 <= (t - start) / 1e9 <= 0.5 + 0.01 + 1e-9
    assert rx.rejections[("ESTOP", "REPEATED_COUNTER")] >= 10


def test_the_fault_holds_until_an_operator_reset_and_is_found_again_while_the_forger_stays(forged_run):
    from can_dbc.values import OperatorRequest

    r, forger = forged_run
    r.vehicle.ecu.estop_in_drive_mode = False
    forger.active = True
    r.vehicle.estop_active = True
    r.run(0.5)
    assert r.trace[-1]["state"] == "ESTOP"
    r.vehicle.estop_active = False
    forger.active = False  # the forger gone; the e-stop released
    r.run(3.0)  # the rejections leave the window (50 frames of 50 ms: 2.5 s); the second sender stays latched
    assert r.trace[-1]["state"] == "ESTOP" and "ESTOP" in r.controller.rx.integrity_faults()
    ticket = r.controller.operator_requests.post(OperatorRequest.RESET_ESTOP)  # the operator acknowledges it
    r.run(0.2)
    assert ticket.accepted and r.trace[-1]["state"] == "DISENGAGED" and r.controller.rx.integrity_faults() == {}


# -- the authenticated mode: a key shared by the e-stop unit, the operator panel and the controller ----------

KEY = bytes.fromhex("000102030405060708090a0b0c0d0e0f")


def test_with_the_key_a_forger_cannot_suppress_the_estop():
    r = Run(secoc_key=KEY)
    forger = ForgingNode(r.db, r.hil.controller_bus.channel_id, "ESTOP", {"ESTOP_ACTIVE": 0, "ESTOP_SOURCE": 0})
    r.hil.nodes.append(forger)
    try:
        r.run(5.0)
        assert r.trace[-1]["state"] == "ENGAGED"  # the signed e-stop frames verified all along
        r.vehicle.ecu.estop_in_drive_mode = False  # its ESTOP frame the one path
        start = r.hil.now_ns
        forger.active = True
        r.vehicle.estop_active = True
        r.run(1.0)
        rx = r.controller.rx
        # every forged frame refused: no key, no MAC (and, unsigned, its FRESHNESS and MAC are 0)
        assert rx.rejections[("ESTOP", "AUTH_FAILED")] == forger.forged >= 19
        t, reason = next((t, d) for t, d in _transitions(r) if t >= start)
        # the genuine press gets through at its first frame: one ESTOP cycle and a control cycle at most
        assert reason.startswith("ENGAGED -> ESTOP: e-stop active"), reason
        assert (t - start) / 1e9 <= ESTOP_CYCLE_S + 0.01 + 1e-9
    finally:
        forger.close()
        r.close()


def test_with_the_key_a_panel_without_it_cannot_engage_and_the_keyed_one_can():
    from can_dbc.values import OperatorRequest
    from sim_bridge.operator_panel import OperatorPanel
    from vehicle.runtime.runtime_config import SafetyConfig

    r = Run(safety=SafetyConfig(engage_when_ready=False), secoc_key=KEY)
    intruder, panel = OperatorPanel(r.db), OperatorPanel(r.db, authenticator=r.authenticator(["OPERATOR_REQUEST"]))
    r.hil.nodes.append(intruder)
    try:
        r.run(2.0)  # everything ready
        intruder.held = OperatorRequest.ENGAGE
        r.run(1.0)
        intruder.held = OperatorRequest.NONE
        r.run(0.3)
        # 13 frames of 100 ms, each refused: no engage. A stream refused 10 times running is a fault itself: the
        # gate e-stops, parked (an ESTOP entered while DISENGAGED clears with its cause)
        assert r.controller.rx.rejections[("OPERATOR_REQUEST", "AUTH_FAILED")] >= 12
        transitions = [d for _, d in _transitions(r)]
        assert transitions == ["DISENGAGED -> ESTOP: CAN integrity: OPERATOR_REQUEST: 10 of its last 10 frames "
                               "rejected"], transitions
        r.hil.nodes.remove(intruder)
        r.hil.nodes.append(panel)
        r.run(5.0)  # the keyed panel's frames push the refusals out of the window (under 10 of 50 after 4.1 s)
        assert r.trace[-1]["state"] == "DISENGAGED" and r.controller.rx.integrity_faults() == {}
        panel.held = OperatorRequest.ENGAGE
        r.run(0.3)
        assert [d for _, d in _transitions(r)][-1] == "DISENGAGED -> ENGAGED: engage request"
    finally:
        r.close()
