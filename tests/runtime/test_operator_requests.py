"""Operator engage / disengage / e-stop reset, end to end in the lockstep HIL: an operator panel's
OPERATOR_REQUEST frames and the control socket of `offroad ctl`, each request answered with what the gate
did, every request, refusal and transition in the controller's events.

Timing: the panel sends every 100 ms, the controller acts in the cycle that receives the frame, so a
press is acted on within 100 ms + one 10 ms cycle."""

from __future__ import annotations

import os
import stat
import subprocess
import sys
import threading

import pytest

from can_dbc.values import OperatorRequest
from lab.harness.lockstep_run import Run
from sim_bridge.operator_panel import OperatorPanel
from vehicle.runtime.operator_requests import OperatorRequests
from vehicle.runtime.runtime_config import SafetyConfig
from vehicle.service.control_socket import ControlServer, ControlSocketError, send_request

PRESS_S = 0.2  # two panel frames: the change is received within 100 ms


@pytest.fixture
def panel_run():
    r = Run(safety=SafetyConfig(engage_when_ready=False))
    panel = OperatorPanel(r.db)
    r.hil.nodes.append(panel)
    yield r, panel
    r.close()


def press(r: Run, panel: OperatorPanel, button: OperatorRequest) -> list[tuple[int, str, str]]:
    """Hold ``button`` for PRESS_S, release it for PRESS_S; the controller's events meanwhile."""
    since = len(r.controller.stats.events)
    panel.held = button
    r.run(PRESS_S)
    panel.held = OperatorRequest.NONE
    r.run(PRESS_S)
    return r.controller.stats.events[since:]


def names(events) -> list[str]:
    return [n for _, n, _ in events]


def test_the_panel_engages_disengages_and_engages_again_and_a_refusal_names_what_failed(panel_run):
    r, panel = panel_run
    r.run(2.0)  # everything ready, nothing engages without a request
    assert r.trace[-1]["state"] == "DISENGAGED"
    # the attitude messages lost: the request is refused, naming the stale input and the unknown attitude
    r.hil.feedback_filter = lambda msg, now: None if msg.arbitration_id == 0x220 else msg
    r.run(0.2)
    refused = press(r, panel, OperatorRequest.ENGAGE)
    assert names(refused)[:2] == ["operator_request", "engage_refused"], refused
    detail = next(d for _, n, d in refused if n == "operator_request_refused")
    assert detail.startswith("ENGAGE: engage refused: inputs stale or invalid (ATTITUDE") and "attitude" in detail
    assert r.trace[-1]["state"] == "DISENGAGED"
    r.hil.feedback_filter = None
    r.run(0.5)
    engaged = press(r, panel, OperatorRequest.ENGAGE)
    assert ("operator_request_accepted", "ENGAGE: engaged") in [(n, d) for _, n, d in engaged]
    assert [d for _, n, d in engaged if n == "transition"] == ["DISENGAGED -> ENGAGED: engage request"]
    # a held ENGAGE repeats nothing: one request, acted on within 100 ms + a cycle of the press
    assert names(engaged).count("operator_request") == 1
    r.run(4.0)
    assert r.trace[-1]["state"] == "ENGAGED" and r.trace[-1]["speed"] > 1.0
    stopping = press(r, panel, OperatorRequest.DISENGAGE)
    assert "ENGAGED -> SOFT_STOP: operator disengage" in [d for _, n, d in stopping if n == "transition"]
    r.run(6.0)  # the soft stop's jerk-limited ramp to standstill (≤ 5 m/s at 1.5 m/s²: under 4 s)
    assert r.trace[-1]["state"] == "DISENGAGED" and r.trace[-1]["speed"] < 0.05
    # the cause was the operator and it has cleared: a new request engages again
    again = press(r, panel, OperatorRequest.ENGAGE)
    assert [d for _, n, d in again if n == "transition"] == ["DISENGAGED -> ENGAGED: engage request"]


def test_an_estop_while_driving_holds_until_an_operator_resets_it(panel_run):
    r, panel = panel_run
    r.run(1.5)
    press(r, panel, OperatorRequest.ENGAGE)
    r.run(3.0)
    assert r.trace[-1]["state"] == "ENGAGED"
    r.vehicle.estop_active = True
    r.run(0.3)
    assert r.trace[-1]["state"] == "ESTOP"
    refused = press(r, panel, OperatorRequest.RESET_ESTOP)  # still pressed: refused, naming the cause
    assert any(n == "estop_reset_refused" and "e-stop active" in d for _, n, d in refused)
    r.vehicle.estop_active = False
    r.run(0.3)
    held = [(n, d) for _, n, d in r.controller.stats.events[-5:]]
    assert ("estop_reset_needed", "the e-stop's cause has cleared; an operator reset leaves ESTOP") in held
    assert r.trace[-1]["state"] == "ESTOP"
    engage = press(r, panel, OperatorRequest.ENGAGE)  # not before a reset
    assert any(n == "operator_request_refused" and "an operator reset leaves ESTOP first" in d for _, n, d in engage)
    reset = press(r, panel, OperatorRequest.RESET_ESTOP)
    assert "ESTOP -> DISENGAGED: e-stop cleared and reset by the operator" in [d for _, n, d in reset
                                                                              if n == "transition"]
    again = press(r, panel, OperatorRequest.ENGAGE)
    assert [d for _, n, d in again if n == "transition"] == ["DISENGAGED -> ENGAGED: engage request"]


def _loop_in_background(r: Run, seconds: float) -> threading.Thread:
    thread = threading.Thread(target=r.run, args=(seconds,), daemon=True)
    thread.start()
    return thread


def test_the_control_socket_engages_says_why_not_and_keeps_others_out(tmp_path):
    r = Run(safety=SafetyConfig(engage_when_ready=False))
    path = tmp_path / "control.sock"
    try:
        with ControlServer(path, r.controller.operator_requests, r.controller.status) as server:
            assert stat.S_IMODE(os.stat(path).st_mode) == 0o660  # the user and the group, never others
            with pytest.raises(ControlSocketError, match="another service answers on this control socket"):
                ControlServer(path, r.controller.operator_requests, r.controller.status)
            loop = _loop_in_background(r, 6.0)
            status = send_request(path, "status")
            assert status["ok"] and status["status"]["gate_state"] == "DISENGAGED"
            nothing = send_request(path, "disengage")
            assert not nothing["ok"] and nothing["outcome"] == "nothing to disengage: the gate is DISENGAGED"
            # wait until the loop has been ready a while (the estimator and the plan), then engage
            while r.t_s < 2.0:
                threading.Event().wait(0.05)
            engaged = send_request(path, "engage")
            assert engaged["ok"] and engaged["outcome"] == "engaged", engaged
            assert engaged["status"]["gate_state"] == "ENGAGED"
            # the command-line client on the same socket
            out = subprocess.run([sys.executable, "-m", "offroad.main", "ctl", "status", "--socket", str(path)],
                                 capture_output=True, text=True, timeout=60)
            assert out.returncode == 0 and "gate ENGAGED" in out.stdout, out.stderr
            bad = subprocess.run([sys.executable, "-m", "offroad.main", "ctl", "status", "--socket",
                                  str(tmp_path / "none.sock")], capture_output=True, text=True, timeout=60)
            assert bad.returncode == 2 and "none.sock: no control socket" in bad.stderr
            assert "Traceback" not in bad.stderr
            loop.join(timeout=120)
            assert server.served == 4  # status, disengage, engage, the CLI's status
        assert not path.exists()  # removed on close
        requests = [d for _, n, d in r.controller.stats.events if n == "operator_request"]
        assert requests == ["DISENGAGE from control socket", "ENGAGE from control socket"]
    finally:
        r.close()


def test_a_stale_socket_is_replaced_and_a_file_that_is_not_one_is_refused(tmp_path):
    import socket

    stale = tmp_path / "stale.sock"
    s = socket.socket(socket.AF_UNIX, socket.SOCK_STREAM)
    s.bind(str(stale))
    s.close()  # a killed service's socket: the file stays, nobody listens
    r_requests = OperatorRequests()
    with ControlServer(stale, r_requests, dict):
        assert send_request(stale, "status")["ok"]
    plain = tmp_path / "plain"
    plain.write_text("not a socket")
    with pytest.raises(ControlSocketError, match="exists and is not a socket"):
        ControlServer(plain, r_requests, dict)
    assert plain.read_text() == "not a socket"  # never written over


def test_engage_when_ready_is_spent_by_an_operator_engagement_and_never_engages_after_its_stop():
    # [safety] engage_when_ready raises one engage the first time everything has been ready 1 s, "never again
    # after a stop": an operator who engages first has taken that one engagement — after the stop that follows,
    # the vehicle stands until someone asks again
    r = Run(safety=SafetyConfig(engage_when_ready=True))
    try:
        r.run(0.05)  # everything ready from the first cycles: the auto-engage is due at ~1.0 s
        r.controller.operator_requests.post(OperatorRequest.ENGAGE)
        r.run(0.05)
        r.controller.operator_requests.post(OperatorRequest.DISENGAGE)  # 40 ms engaged: a few cm/s at most
        r.run(0.6)  # the soft stop ends well before the auto-engage would be due
        transitions = [d for _, n, d in r.controller.stats.events if n == "transition"]
        assert transitions == ["DISENGAGED -> ENGAGED: engage request", "ENGAGED -> SOFT_STOP: operator disengage",
                               "SOFT_STOP -> DISENGAGED: stopped"], transitions
        r.run(3.0)  # 3 s more of everything ready: no engagement of its own
        transitions = [d for _, n, d in r.controller.stats.events if n == "transition"]
        assert r.trace[-1]["state"] == "DISENGAGED" and len(transitions) == 3, transitions
    finally:
        r.close()
