"""Takes a vcan link down under a running controller, timed from what the controller itself reports.

Run as a separate process next to ``offroad run`` (standard library only: one interpreter for the whole
watch, not one ``offroad ctl`` start per poll — in the guest a start costs more than a short engagement
lasts). It asks the control socket for the gate's state every ``--poll-s``; ``--delay-s`` after the first
ENGAGED it sets the link down for ``--down-s``, then up again, and writes what it saw as JSON: whether the
gate engaged, its state at the last answer before the link went down, whether the controller was still
running (and that last answer whole), and the CLOCK_MONOTONIC times (the controller's own event clock)
of both edges — the down edge bracketed by the start and the end of the ``ip`` command.

    python link_fault.py --socket ctl.sock --pid PID --link vcant1 --report fault.json
"""

from __future__ import annotations

import argparse
import json
import os
import socket
import subprocess
import time


def _status(path: str) -> dict | None:
    try:
        with socket.socket(socket.AF_UNIX, socket.SOCK_STREAM) as sock:
            sock.settimeout(1.0)
            sock.connect(path)
            sock.sendall(b'{"request": "status"}\n')
            line = sock.makefile("rb").readline()
        status = json.loads(line)["status"]
        return status if isinstance(status.get("gate_state"), str) else None
    except (OSError, ValueError, KeyError, TypeError, AttributeError):
        return None  # not listening yet, or gone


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
    ap.add_argument("--wait-s", type=float, default=30.0)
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
        if state == "ENGAGED" and engaged_at is None:
            engaged_at = time.monotonic()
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
