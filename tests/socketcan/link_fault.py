"""Takes a vcan link down under a running controller, timed from what the controller itself reports.

Run as a separate process next to ``offroad run`` (standard library only: one interpreter for the whole
watch, not one ``offroad ctl`` start per poll — in the guest a start costs more than a short engagement
lasts). It asks the control socket for the gate's state every ``--poll-s`` and, until the gate has engaged,
sends an engage request whenever it stands DISENGAGED (as reengage.py does: ``--engage-when-ready``'s one
request may find no second of everything ready in a loaded guest); ``--delay-s`` after the first
ENGAGED (the state, or a transition into it among the status's recent events: an engagement that a host
under load cuts shorter than a poll is seen too) it sets the link down for ``--down-s``, then up again, and
writes what it saw as JSON: whether the gate engaged, its state at the last answer before the link went
down, whether the controller was still running (and that last answer whole), and the CLOCK_MONOTONIC times
(the controller's own event clock) of both edges — the down edge bracketed by the start and the end of the
``ip`` command.

    python link_fault.py --socket ctl.sock --pid PID --link vcant1 --report fault.json
"""

from __future__ import annotations

import json
import os
import subprocess
import sys
import time

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))  # run with -I: the script's folder is not on the path
from control_client import alive, engaged, request, status, watcher_arguments  # noqa: E402


def main() -> int:
    ap = watcher_arguments(__doc__.splitlines()[0], poll_s=0.05)
    ap.add_argument("--link", required=True)
    ap.add_argument("--delay-s", type=float, default=0.5)
    ap.add_argument("--down-s", type=float, default=1.0)
    a = ap.parse_args()
    report: dict = {"engaged_seen": False, "state_before_down": None, "alive_at_down": False,
                    "down_ns": None, "down_done_ns": None, "up_ns": None}
    deadline = time.monotonic() + a.wait_s
    engaged_at = None
    while time.monotonic() < deadline and alive(a.pid):
        found = status(a.socket)
        state = None if found is None else found["gate_state"]
        if found is not None:
            report["state_before_down"], report["last_status"] = state, found
        if engaged_at is None and engaged(found):
            engaged_at = time.monotonic()  # an engagement shorter than a poll is seen too: the status's events
            report["engaged_seen"] = True
        elif engaged_at is None and state == "DISENGAGED" and request(a.socket, "engage"):
            engaged_at = time.monotonic()  # acknowledged: the gate engaged in the loop's cycle that took it
            report["engaged_seen"] = True
        if engaged_at is not None and time.monotonic() - engaged_at >= a.delay_s:
            break
        time.sleep(a.poll_s)
    if engaged_at is not None and alive(a.pid):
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
