"""Takes a vcan link down under a running controller, timed from what the controller itself reports.

Run as a separate process next to ``offroad run`` (standard library only: one interpreter for the whole
watch, not one ``offroad ctl`` start per poll — in the guest a start costs more than a short engagement
lasts). It asks the control socket for the gate's state every ``--poll-s``; ``--delay-s`` after the first
ENGAGED (the state, or a transition into it among the status's recent events: an engagement that a host
under load cuts shorter than a poll is seen too) it sets the link down for ``--down-s``, then up again, and
writes what it saw as JSON: whether the gate engaged, its state at the last answer before the link went
down, whether the controller was still running (and that last answer whole), and the CLOCK_MONOTONIC times
(the controller's own event clock) of both edges — the down edge bracketed by the start and the end of the
``ip`` command.

    python link_fault.py --socket ctl.sock --pid PID --link vcant1 --report fault.json
"""

from __future__ import annotations

import argparse
import json
import os
import socket
import subprocess
import time


def _answer(path: str, request: str, timeout_s: float = 1.0) -> dict | None:
    """The control socket's answer to ``request`` (one JSON line each way); None where it does not answer."""
    try:
        with socket.socket(socket.AF_UNIX, socket.SOCK_STREAM) as sock:
            sock.settimeout(timeout_s)
            sock.connect(path)
            sock.sendall(json.dumps({"request": request}).encode() + b"\n")
            line = sock.makefile("rb").readline()
        answer = json.loads(line)
        return answer if isinstance(answer, dict) else None
    except (OSError, ValueError):
        return None  # not listening yet, or gone


def _status(path: str) -> dict | None:
    answer = _answer(path, "status")
    status = None if answer is None else answer.get("status")
    return status if isinstance(status, dict) and isinstance(status.get("gate_state"), str) else None


def _request(path: str, request: str) -> bool:
    """Send an operator request; True where the socket answered it ``ok`` (the answer waits for the loop)."""
    answer = _answer(path, request, timeout_s=3.0)
    return bool(answer is not None and answer.get("ok"))


def _engaged_event(status: dict | None) -> bool:
    """Whether the status's recent events hold a transition into ENGAGED."""
    events = [] if status is None else status.get("events") or []
    return any(isinstance(e, dict) and " -> ENGAGED" in str(e.get("detail", "")) for e in events)


def _alive(pid: int) -> bool:
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    return True


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--socket", required=True)
    ap.add_argument("--pid", type=int, required=True)
    ap.add_argument("--link", required=True)
    ap.add_argument("--report", required=True)
    ap.add_argument("--delay-s", type=float, default=0.5)
    ap.add_argument("--down-s", type=float, default=1.0)
    ap.add_argument("--poll-s", type=float, default=0.05)
    ap.add_argument("--wait-s", type=float, default=600.0)  # the controller exits first (its --duration)
    a = ap.parse_args()
    report: dict = {"engaged_seen": False, "state_before_down": None, "alive_at_down": False,
                    "down_ns": None, "down_done_ns": None, "up_ns": None}
    deadline = time.monotonic() + a.wait_s
    engaged_at = None
    while time.monotonic() < deadline and _alive(a.pid):
        status = _status(a.socket)
        state = None if status is None else status["gate_state"]
        if status is not None:
            report["state_before_down"], report["last_status"] = state, status
        if engaged_at is None and (state == "ENGAGED" or _engaged_event(status)):
            engaged_at = time.monotonic()  # an engagement shorter than a poll is seen too: the status's events
            report["engaged_seen"] = True
        if engaged_at is not None and time.monotonic() - engaged_at >= a.delay_s:
            break
        time.sleep(a.poll_s)
    if engaged_at is not None and _alive(a.pid):
        report["alive_at_down"] = True
        report["down_ns"] = time.monotonic_ns()
        subprocess.run(["ip", "link", "set", "down", a.link], check=True)
        report["down_done_ns"] = time.monotonic_ns()  # in the guest, starting `ip` alone takes a few 100 ms
        time.sleep(a.down_s)
        report["up_ns"] = time.monotonic_ns()
        subprocess.run(["ip", "link", "set", "up", a.link], check=True)
    with open(a.report, "w") as f:
        json.dump(report, f)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
