"""The controller's control socket from a watcher process beside ``offroad run`` (standard library only: the
watchers run with ``python -I``, one interpreter for a whole watch): ask, read the gate's state, see an
engagement, tell whether the controller still runs. Shared by link_fault.py and reengage.py."""

from __future__ import annotations

import argparse
import json
import os
import socket


def answer(path: str, request: str, timeout_s: float = 1.0) -> dict | None:
    """The control socket's answer to ``request`` (one JSON line each way); None where it does not answer."""
    try:
        with socket.socket(socket.AF_UNIX, socket.SOCK_STREAM) as sock:
            sock.settimeout(timeout_s)
            sock.connect(path)
            sock.sendall(json.dumps({"request": request}).encode() + b"\n")
            line = sock.makefile("rb").readline()
        reply = json.loads(line)
        return reply if isinstance(reply, dict) else None
    except (OSError, ValueError):
        return None  # not listening yet, or gone


def status(path: str) -> dict | None:
    """The controller's status (its ``gate_state`` a string), or None where it does not answer."""
    reply = answer(path, "status")
    found = None if reply is None else reply.get("status")
    return found if isinstance(found, dict) and isinstance(found.get("gate_state"), str) else None


def request(path: str, name: str) -> bool:
    """Send an operator request; True where the socket answered it ``ok`` (the answer waits for the loop)."""
    reply = answer(path, name, timeout_s=3.0)
    return bool(reply is not None and reply.get("ok"))


def engaged(found: dict | None) -> bool:
    """Whether a status shows the gate ENGAGED, now or among its recent events (a transition into ENGAGED):
    an engagement that a host under load cuts shorter than a poll is seen too."""
    if found is None:
        return False
    events = found.get("events") or []
    return found["gate_state"] == "ENGAGED" or any(
        isinstance(e, dict) and " -> ENGAGED" in str(e.get("detail", "")) for e in events)


def alive(pid: int) -> bool:
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    return True


def watcher_arguments(description: str, poll_s: float) -> argparse.ArgumentParser:
    """The options every watcher takes: the control socket, the controller's pid (it watches while that
    runs), where to write its report, how often to ask, and how long at most (the controller exits first, at
    its --duration)."""
    ap = argparse.ArgumentParser(description=description)
    ap.add_argument("--socket", required=True)
    ap.add_argument("--pid", type=int, required=True)
    ap.add_argument("--report", required=True)
    ap.add_argument("--poll-s", type=float, default=poll_s)
    ap.add_argument("--wait-s", type=float, default=600.0)
    return ap
