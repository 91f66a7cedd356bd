"""A safety driver at the control socket: engages the gate each time it stands DISENGAGED, until the run ends.

Run as a separate process next to ``offroad run --engage-when-ready`` (standard library only:
control_client.py). It asks for the gate's state every ``--poll-s`` and sends ``{"request": "engage"}``
whenever the state is DISENGAGED — the first engagement too: ``--engage-when-ready`` raises its one request
only after 1 s of everything ready, which a guest whose IMU frames come 30 ms late every few hundred
milliseconds may not give within the run — the gate accepts it only where everything is ready in that cycle,
as for any operator. It writes what it did as JSON: whether it saw the gate engaged (the state, or a
transition into ENGAGED among the status's recent events), engage requests sent and the ones the socket
acknowledged.

    python reengage.py --socket ctl.sock --pid PID --report reengage.json
"""

from __future__ import annotations

import json
import os
import sys
import time

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))  # run with -I: the script's folder is not on the path
from control_client import alive, engaged, request, status, watcher_arguments  # noqa: E402


def main() -> int:
    a = watcher_arguments(__doc__.splitlines()[0], poll_s=0.2).parse_args()
    report = {"engaged_seen": False, "requests": 0, "acknowledged": 0}
    deadline = time.monotonic() + a.wait_s
    while time.monotonic() < deadline and alive(a.pid):
        found = status(a.socket)
        if found is not None:
            report["engaged_seen"] |= engaged(found)
            if found["gate_state"] == "DISENGAGED":
                report["requests"] += 1
                report["acknowledged"] += request(a.socket, "engage")
        time.sleep(a.poll_s)
    with open(a.report, "w") as f:
        json.dump(report, f)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
